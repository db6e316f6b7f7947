// DICOM CT series (one file per slice) through ITK's GDCM classes.
// GDCMSeriesFileNames groups the files of a folder into series and sorts each by
// Image Position (Patient) along the slice normal; ImageSeriesReader stacks them.
// ImageSeriesReader only warns about gaps and silently assumes 1 mm for coincident
// slices, so both are checked here and refused: a wrong slice spacing is a silently
// wrong CT geometry.
#include "IO/ITKSupport.h"

#include "Core/Error.h"
#include "IO/ITKBridge.h"

#include <gdcm-3.0/gdcmReader.h> // GDCM through ITK: its include folder is not on our path
#include <itkGDCMImageIO.h>
#include <itkGDCMSeriesFileNames.h>
#include <itkImage.h>
#include <itkImageFileWriter.h>
#include <itkImageSeriesReader.h>
#include <itkMetaDataObject.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <new>
#include <random>
#include <sstream>

namespace mtfn::itkbridge {
namespace {

using SeriesImage = itk::Image<float, 3>;

std::array<double, 3> headerOrigin(const std::string& file) {
  auto io = itk::GDCMImageIO::New();
  io->SetFileName(file);
  io->ReadImageInformation();
  return {io->GetOrigin(0), io->GetOrigin(1), io->GetOrigin(2)};
}

/// Refuse stacks whose geometry ImageSeriesReader would get wrong without an error.
void checkSlicePositions(const SeriesImage& image, const std::vector<std::string>& files) {
  if (files.size() < 2) return;
  const auto first = headerOrigin(files.front());
  const auto last = headerOrigin(files.back());
  const auto& dir = image.GetDirection();
  double length = 0, along = 0;
  for (int r = 0; r < 3; ++r) {
    const double d = last[r] - first[r];
    length += d * d;
    along += d * dir[r][2];
  }
  length = std::sqrt(length);
  if (length < 1e-6) throw InputError("its " + std::to_string(files.size()) + " slices all lie at one position");
  // Positions off the slice normal mean a tilted gantry (a sheared grid), which a
  // direction matrix and a spacing cannot describe.
  if (std::abs(along) / length < 1.0 - 1e-6)
    throw InputError("its slice positions do not follow the slice normal (gantry tilt); resample it first");

  double deviation = 0;
  itk::ExposeMetaData<double>(image.GetMetaDataDictionary(), "ITK_non_uniform_sampling_deviation", deviation);
  const double spacing = image.GetSpacing()[2];
  if (deviation > 1e-3 * spacing) {
    std::ostringstream s;
    s << "its slices are not evenly spaced (a gap differs by " << deviation << " mm from the mean spacing " << spacing
      << " mm): missing or duplicated slices";
    throw InputError(s.str());
  }
}

/// Why a slice's Pixel Data is shorter than its length field says, or "": GDCM reads a cut
/// slice with a console warning only, padding the pixels (a silently wrong CT). Reading the
/// Pixel Data element without its value leaves the stream where the value would end.
/// Encapsulated (compressed) pixel data has no such length and is left to the decoder.
std::string truncatedSlice(const std::string& file) {
  gdcm::Reader r;
  r.SetFileName(file.c_str());
  if (!r.ReadSelectedTags({gdcm::Tag(0x7fe0, 0x0010)}, false)) return ""; // unreadable: ITK's error follows
  const double need = static_cast<double>(r.GetStreamCurrentPosition());
  std::error_code ec;
  const double have = static_cast<double>(std::filesystem::file_size(file, ec));
  if (ec || have >= need) return "";
  std::ostringstream s;
  s.precision(15);
  s << "the slice " << file << " is cut short: its pixel data ends at byte " << need << ", the file holds " << have;
  return s.str();
}

} // namespace

RawImage readDicomSeries(const std::string& folder) {
  try {
    auto names = itk::GDCMSeriesFileNames::New();
    names->SetUseSeriesDetails(true);
    names->SetDirectory(folder);
    const std::vector<std::string> uids = names->GetSeriesUIDs();
    if (uids.empty()) throw InputError("the folder holds no DICOM image series");
    if (uids.size() > 1)
      throw InputError("the folder holds " + std::to_string(uids.size()) +
                       " DICOM series; give a folder with exactly one");
    const std::vector<std::string> files = names->GetFileNames(uids.front());
    if (files.empty()) throw InputError("the folder's DICOM series has no readable files");

    auto io = itk::GDCMImageIO::New();
    io->SetFileName(files.front());
    io->ReadImageInformation();
    if (io->GetNumberOfComponents() != 1)
      throw InputError("its images have " + std::to_string(io->GetNumberOfComponents()) +
                       " components per pixel (colour); one scalar per pixel is needed");
    if (files.size() > 1 && io->GetNumberOfDimensions() > 2 && io->GetDimensions(2) > 1)
      throw InputError("it is a series of multi-frame files; one slice per file is needed");

    for (const std::string& f : files) {
      const std::string problem = truncatedSlice(f);
      if (!problem.empty()) throw InputError(problem);
    }

    auto reader = itk::ImageSeriesReader<SeriesImage>::New();
    reader->SetImageIO(io);
    reader->SetFileNames(files);
    reader->ForceOrthogonalDirectionOn();
    reader->MetaDataDictionaryArrayUpdateOff();
    // Uneven spacing is refused below with a clear message, not just warned about.
    reader->SetSpacingWarningRelThreshold(std::numeric_limits<double>::infinity());
    reader->Update();
    SeriesImage::Pointer image = reader->GetOutput();
    checkSlicePositions(*image, files);

    RawImage raw;
    raw.dimensions = 3;
    const auto size = image->GetLargestPossibleRegion().GetSize();
    for (int d = 0; d < 3; ++d) {
      if (size[d] == 0 || size[d] > static_cast<itk::SizeValueType>(std::numeric_limits<int>::max()))
        throw InputError("its grid size is out of range");
      raw.size[d] = static_cast<int>(size[d]);
      raw.spacing[d] = image->GetSpacing()[d];
      raw.origin[d] = image->GetOrigin()[d];
      for (int c = 0; c < 3; ++c) raw.direction[d * 3 + c] = image->GetDirection()[d][c];
    }
    const float* values = image->GetBufferPointer();
    raw.values.assign(values, values + image->GetLargestPossibleRegion().GetNumberOfPixels());
    return raw;
  } catch (const itk::ExceptionObject& e) { throw InputError(describe(e)); } catch (const std::bad_alloc&) {
    throw InputError("not enough memory for the voxels of the series");
  }
}

namespace {

/// A DICOM Decimal String (at most 16 characters) as precise as fits.
std::string decimalString(double v) {
  char buffer[64];
  for (int digits = 12; digits > 1; --digits) {
    std::snprintf(buffer, sizeof buffer, "%.*g", digits, v);
    if (std::string(buffer).size() <= 16) break;
  }
  return buffer;
}

/// A fresh UID under the 2.25 root: "2.25." + a random 128-bit number in decimal
/// (DICOM PS3.5 B.2), so written series never collide without a registered root.
std::string newUid() {
  std::random_device rd;
  std::uint32_t limbs[4]; // most significant first
  for (auto& l : limbs) l = rd();
  std::string digits;
  bool nonZero = true;
  while (nonZero) {
    std::uint64_t remainder = 0;
    nonZero = false;
    for (auto& l : limbs) {
      const std::uint64_t cur = (remainder << 32) | l;
      l = static_cast<std::uint32_t>(cur / 10);
      remainder = cur % 10;
      nonZero = nonZero || l != 0;
    }
    digits.insert(digits.begin(), static_cast<char>('0' + remainder));
  }
  return "2.25." + digits;
}

} // namespace

void writeDicomSeries(const RawImage& volume, const std::string& folder) {
  const auto& D = volume.direction;
  const double det =
      D[0] * (D[4] * D[8] - D[5] * D[7]) - D[1] * (D[3] * D[8] - D[5] * D[6]) + D[2] * (D[3] * D[7] - D[4] * D[6]);
  if (volume.dimensions != 3 || !(det > 0))
    throw InputError("a DICOM series needs a 3D volume with a right-handed direction matrix");
  const size_t sliceCount = static_cast<size_t>(volume.size[0]) * volume.size[1];
  if (volume.values.size() != sliceCount * volume.size[2] || sliceCount == 0)
    throw InputError("the volume holds no or mismatched values");

  try {
    using Slice = itk::Image<std::int16_t, 2>;
    const std::string study = newUid(), series = newUid(), frame = newUid();
    std::string orientation;
    for (int c = 0; c < 2; ++c) {
      for (int r = 0; r < 3; ++r) orientation += (orientation.empty() ? "" : "\\") + decimalString(D[r * 3 + c]);
    }
    for (int k = 0; k < volume.size[2]; ++k) {
      auto slice = Slice::New();
      Slice::SizeType size;
      size[0] = static_cast<itk::SizeValueType>(volume.size[0]);
      size[1] = static_cast<itk::SizeValueType>(volume.size[1]);
      slice->SetRegions(size);
      Slice::SpacingType spacing;
      spacing[0] = volume.spacing[0];
      spacing[1] = volume.spacing[1];
      slice->SetSpacing(spacing);
      slice->Allocate();
      const float* in = volume.values.data() + sliceCount * static_cast<size_t>(k);
      std::int16_t* out = slice->GetBufferPointer();
      for (size_t i = 0; i < sliceCount; ++i) out[i] = static_cast<std::int16_t>(in[i]);

      // Slice origin: origin + direction * diag(spacing) * (0, 0, k).
      std::string position;
      for (int r = 0; r < 3; ++r) {
        const double p = volume.origin[r] + D[r * 3 + 2] * volume.spacing[2] * k;
        position += (r ? "\\" : "") + decimalString(p);
      }
      itk::MetaDataDictionary& dict = slice->GetMetaDataDictionary();
      auto set = [&dict](const char* tag, const std::string& value) {
        itk::EncapsulateMetaData<std::string>(dict, tag, value);
      };
      set("0008|0016", "1.2.840.10008.5.1.4.1.1.2"); // CT Image Storage
      set("0008|0018", newUid());
      set("0008|0008", "DERIVED\\SECONDARY");
      set("0008|0060", "CT");
      set("0028|0004", "MONOCHROME2");
      set("0020|000d", study);
      set("0020|000e", series);
      set("0020|0052", frame);
      set("0020|0011", "1");
      set("0020|0013", std::to_string(k + 1));
      set("0020|0032", position);
      set("0020|0037", orientation);
      set("0018|0050", decimalString(volume.spacing[2]));
      set("0018|0088", decimalString(volume.spacing[2]));
      set("0028|1052", "0"); // stored values are HU: identity rescale
      set("0028|1053", "1");

      auto io = itk::GDCMImageIO::New();
      io->KeepOriginalUIDOn(); // the UIDs above, one study and series for all slices
      char name[32];
      std::snprintf(name, sizeof name, "slice%04d.dcm", k);
      auto writer = itk::ImageFileWriter<Slice>::New();
      writer->SetImageIO(io);
      writer->SetFileName(folder + "/" + name);
      writer->SetInput(slice);
      writer->Update();
    }
  } catch (const itk::ExceptionObject& e) { throw InputError(describe(e)); } catch (const std::bad_alloc&) {
    throw InputError("not enough memory to write the series");
  }
}

} // namespace mtfn::itkbridge
