// One-file images (NRRD, MetaImage, NIfTI; 2D or 3D) through ITK's ImageIO classes.
// The IO object is chosen from the format, never from ITK's factories, so the build
// needs no IO-factory registration and an unknown file is never silently accepted.
// Reading goes through the ImageIO directly (not ImageFileReader) so that the header
// can be checked before any voxel is allocated and a bad geometry (zero spacing, a
// singular direction) reaches the caller's check instead of an ITK exception, and so
// that a short data read, which MetaIO and NIfTI do not report, is caught.
#include "IO/ITKSupport.h"

#include "Core/Error.h"
#include "IO/ITKBridge.h"

#include <itkImage.h>
#include <itkImageFileWriter.h>
#include <itkMetaImageIO.h>
#include <itkNiftiImageIO.h>
#include <itkNrrdImageIO.h>

#include <limits>
#include <new>
#include <sstream>

namespace mtfn::itkbridge {
namespace {

itk::ImageIOBase::Pointer makeImageIO(FileFormat format) {
  switch (format) {
    case FileFormat::Nrrd: return itk::NrrdImageIO::New().GetPointer();
    case FileFormat::MetaImage: return itk::MetaImageIO::New().GetPointer();
    case FileFormat::Nifti: return itk::NiftiImageIO::New().GetPointer();
  }
  throw InputError("unsupported file format");
}

const char* formatName(FileFormat format) {
  switch (format) {
    case FileFormat::Nrrd: return "NRRD";
    case FileFormat::MetaImage: return "MetaImage";
    case FileFormat::Nifti: return "NIfTI";
  }
  return "image";
}

/// Header checks that must happen before ITK touches the voxel data.
void checkHeader(const itk::ImageIOBase& io) {
  const unsigned nd = io.GetNumberOfDimensions();
  std::ostringstream sizes;
  for (unsigned d = 0; d < nd; ++d) sizes << (d ? "x" : "") << io.GetDimensions(d);
  if (io.GetNumberOfComponents() != 1 || io.GetPixelType() != itk::IOPixelEnum::SCALAR) {
    std::ostringstream s;
    s << "it has " << io.GetNumberOfComponents() << " components per voxel (pixel type "
      << itk::ImageIOBase::GetPixelTypeAsString(io.GetPixelType())
      << "), a vector or colour image; one scalar per voxel is needed";
    throw InputError(s.str());
  }
  if (nd < 2) throw InputError("it has " + std::to_string(nd) + " dimension(s); 2 or 3 are needed");
  for (unsigned d = 3; d < nd; ++d) {
    if (io.GetDimensions(d) != 1)
      throw InputError("it is a " + std::to_string(nd) + "D image (size " + sizes.str() +
                       "); a single 2D or 3D scalar image is needed");
  }
  double count = 1;
  for (unsigned d = 0; d < nd; ++d) {
    if (io.GetDimensions(d) == 0) throw InputError("it has no voxels (size " + sizes.str() + ")");
    if (d < 3 && io.GetDimensions(d) > static_cast<itk::SizeValueType>(std::numeric_limits<int>::max()))
      throw InputError("its size " + sizes.str() + " is out of range");
    count *= static_cast<double>(io.GetDimensions(d));
  }
  // A corrupt header can claim any size; refuse what no CT or fluoro image comes near
  // (2^34 voxels = 64 GiB of float) instead of trying to allocate it.
  if (count > 17179869184.0) throw InputError("its header claims " + sizes.str() + " voxels, an implausible size");
}

} // namespace

RawImage readImageFile(const std::string& path, FileFormat format) {
  try {
    // Header checks of our own first: each format's reader takes some corrupt headers
    // silently (ITKSupport.h).
    const std::string problem = format == FileFormat::MetaImage ? metaImageProblem(path)
                                : format == FileFormat::Nifti   ? niftiDataProblem(path)
                                                                : nrrdProblem(path);
    if (!problem.empty()) throw InputError(problem);
    itk::ImageIOBase::Pointer io = makeImageIO(format);
    if (!io->CanReadFile(path.c_str()))
      throw InputError(std::string("it is not a readable ") + formatName(format) +
                       " file (corrupt header or wrong format)");
    io->SetFileName(path);
    try {
      io->ReadImageInformation();
    } catch (const itk::ExceptionObject& e) {
      // MetaIO's failure carries a stale errno ("No such file or directory") instead
      // of the cause, which it printed on the console; say what is known.
      if (format == FileFormat::MetaImage) throw InputError("its MetaImage header cannot be parsed (corrupt file?)");
      throw InputError(std::string("its ") + formatName(format) + " header cannot be read: " + describe(e));
    }
    checkHeader(*io);

    const unsigned nd = io->GetNumberOfDimensions();
    RawImage raw;
    raw.dimensions = nd >= 3 ? 3 : 2;
    raw.size = {1, 1, 1};
    for (unsigned d = 0; d < nd && d < 3; ++d) {
      raw.size[d] = static_cast<int>(io->GetDimensions(d));
      raw.spacing[d] = io->GetSpacing(d);
      raw.origin[d] = io->GetOrigin(d);
      const std::vector<double> axis = io->GetDirection(d);
      for (unsigned r = 0; r < nd && r < 3; ++r) raw.direction[r * 3 + d] = axis[r];
    }

    itk::ImageIORegion region(nd);
    for (unsigned d = 0; d < nd; ++d) {
      region.SetIndex(d, 0);
      region.SetSize(d, io->GetDimensions(d));
    }
    io->SetIORegion(region);
    const size_t count = static_cast<size_t>(raw.size[0]) * raw.size[1] * raw.size[2];
    FloatSamples samples = readScalarsAsFloat(*io, count, 0xA5);
    if (samples.tailUntouched) {
      // Either a short read (MetaIO only prints a message) or a value equal to the
      // pattern: a second pattern tells them apart.
      samples = readScalarsAsFloat(*io, count, 0x5A);
      if (samples.tailUntouched) throw InputError("its voxel data is incomplete (truncated file?)");
    }
    raw.values = std::move(samples.values);
    return raw;
  } catch (const itk::ExceptionObject& e) { throw InputError(describe(e)); } catch (const std::bad_alloc&) {
    throw InputError("not enough memory for the voxels its header declares");
  }
}

namespace {

template <class T, unsigned D>
void writeTyped(const RawImage& raw, const std::string& path, itk::ImageIOBase* io, bool compress) {
  using Image = itk::Image<T, D>;
  typename Image::SizeType size;
  typename Image::SpacingType spacing;
  typename Image::PointType origin;
  typename Image::DirectionType direction;
  for (unsigned d = 0; d < D; ++d) {
    size[d] = static_cast<itk::SizeValueType>(raw.size[d]);
    spacing[d] = raw.spacing[d];
    origin[d] = raw.origin[d];
    for (unsigned c = 0; c < D; ++c) direction[d][c] = raw.direction[d * 3 + c];
  }
  auto image = Image::New();
  image->SetRegions(size);
  image->SetSpacing(spacing);
  image->SetOrigin(origin);
  image->SetDirection(direction);
  image->Allocate();
  T* out = image->GetBufferPointer();
  // The caller has checked integer targets for range and integrality: a plain cast.
  for (size_t i = 0; i < raw.values.size(); ++i) out[i] = static_cast<T>(raw.values[i]);

  auto writer = itk::ImageFileWriter<Image>::New();
  writer->SetImageIO(io);
  writer->SetFileName(path);
  writer->SetInput(image);
  writer->SetUseCompression(compress);
  writer->Update();
}

template <unsigned D>
void writeDim(const RawImage& raw, const std::string& path, itk::ImageIOBase* io, DiskScalar onDisk, bool compress) {
  switch (onDisk) {
    case DiskScalar::UInt8: writeTyped<unsigned char, D>(raw, path, io, compress); return;
    case DiskScalar::UInt16: writeTyped<unsigned short, D>(raw, path, io, compress); return;
    case DiskScalar::Int16: writeTyped<short, D>(raw, path, io, compress); return;
    case DiskScalar::Float32: writeTyped<float, D>(raw, path, io, compress); return;
  }
}

} // namespace

void writeImageFile(const RawImage& raw, const std::string& path, FileFormat format, DiskScalar onDisk, bool compress) {
  const size_t count = static_cast<size_t>(raw.size[0]) * raw.size[1] * raw.size[2];
  if (raw.values.size() != count || count == 0) throw InputError("the image holds no or mismatched values");
  try {
    itk::ImageIOBase::Pointer io = makeImageIO(format);
    if (raw.dimensions == 2) {
      writeDim<2>(raw, path, io.GetPointer(), onDisk, compress);
    } else {
      writeDim<3>(raw, path, io.GetPointer(), onDisk, compress);
    }
  } catch (const itk::ExceptionObject& e) { throw InputError(describe(e)); } catch (const std::bad_alloc&) {
    throw InputError("not enough memory to write the image");
  }
}

} // namespace mtfn::itkbridge
