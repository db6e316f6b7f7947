// A DICOM X-ray file through ITK's GDCMImageIO: it decodes the compressed transfer
// syntaxes (JPEG Lossless, JPEG-LS, JPEG 2000, RLE) and returns a multi-frame file as a
// 3D image whose third axis is the frame; the header tags come from its dictionary.
#include "IO/ITKSupport.h"

#include "Core/Error.h"
#include "IO/XRayDicomBridge.h"

#include <gdcm-3.0/gdcmReader.h> // GDCM through ITK: its include folder is not on our path
#include <gdcm-3.0/gdcmTrace.h>
#include <gdcm-3.0/gdcmTransferSyntax.h>
#include <itkGDCMImageIO.h>
#include <itkImage.h>
#include <itkImageFileReader.h>
#include <itkMetaDataObject.h>

#include <new>

namespace mtfn::itkbridge {

XRayDicomRaw readXRayDicomFile(const std::string& path, int frame, const std::vector<std::string>& tagKeys) {
  // GDCM reports vendors' private tags it does not know ("Missing dict entry", "Inconsistent
  // VR") as warnings on stderr: nothing a user can act on, and noise beside the tool's output.
  gdcm::Trace::WarningOff();
  try {
    auto io = itk::GDCMImageIO::New();
    if (!io->CanReadFile(path.c_str())) throw InputError("not a DICOM file GDCM can read");
    io->SetFileName(path);
    io->ReadImageInformation();
    if (io->GetNumberOfComponents() != 1)
      throw InputError("its pixels have " + std::to_string(io->GetNumberOfComponents()) +
                       " components (colour); a grey X-ray image is needed");
    XRayDicomRaw raw;
    raw.columns = static_cast<int>(io->GetDimensions(0));
    raw.rows = static_cast<int>(io->GetDimensions(1));
    raw.frames = io->GetNumberOfDimensions() > 2 ? static_cast<int>(io->GetDimensions(2)) : 1;
    if (frame < 0 || frame >= raw.frames)
      throw InputError("frame " + std::to_string(frame) + " does not exist (the file has " +
                       std::to_string(raw.frames) +
                       (raw.frames == 1 ? " frame)" : " frames, 0 to " + std::to_string(raw.frames - 1) + ")"));
    const itk::MetaDataDictionary& dict = io->GetMetaDataDictionary();
    for (const std::string& key : tagKeys) {
      std::string v;
      if (itk::ExposeMetaData<std::string>(dict, key, v)) {
        const auto b = v.find_first_not_of(" \t\r\n");
        const auto e = v.find_last_not_of(std::string(" \t\r\n\0", 5));
        v = b == std::string::npos ? "" : v.substr(b, e - b + 1);
        raw.tags[key] = v;
      }
    }

    // GDCMImageIO's dictionary holds the data set only, not the file meta information
    // (group 0002) where the transfer syntax is: read that header from the file.
    for (const std::string& key : tagKeys) {
      if (key != "0002|0010" || raw.tags.count(key)) continue;
      gdcm::Reader meta;
      meta.SetFileName(path.c_str());
      if (meta.ReadUpToTag(gdcm::Tag(0x0008, 0x0000))) {
        const gdcm::TransferSyntax& ts = meta.GetFile().GetHeader().GetDataSetTransferSyntax();
        if (ts.IsValid() && ts.GetString()) raw.tags[key] = ts.GetString();
      }
    }

    using Image = itk::Image<float, 3>;
    auto reader = itk::ImageFileReader<Image>::New();
    reader->SetImageIO(io);
    reader->SetFileName(path);
    reader->Update();
    const Image* img = reader->GetOutput();
    const size_t plane = static_cast<size_t>(raw.columns) * raw.rows;
    if (img->GetLargestPossibleRegion().GetNumberOfPixels() < plane * raw.frames)
      throw InputError("its pixel data are shorter than its header declares");
    const float* p = img->GetBufferPointer() + plane * static_cast<size_t>(frame);
    raw.pixels.assign(p, p + plane);
    return raw;
  } catch (const itk::ExceptionObject& e) { throw InputError(describe(e)); } catch (const std::bad_alloc&) {
    throw InputError("not enough memory for its pixel data");
  }
}

} // namespace mtfn::itkbridge
