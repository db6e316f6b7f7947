#pragma once
// Plain-data boundary to XRayDicomITK.cxx (ITK/GDCM): like ITKBridge.h this header
// includes neither ITK nor Eigen (Docs/Dependencies.md).
#include <map>
#include <string>
#include <vector>

namespace mtfn::itkbridge {

/// One frame of a DICOM X-ray image file and the header tags asked for.
struct XRayDicomRaw {
  int columns = 0, rows = 0, frames = 0;
  std::vector<float> pixels; ///< the requested frame, row 0 first, rescale applied
  /// "gggg|eeee" (lower-case hex, as GDCM names them) -> the value as stored, trimmed;
  /// only the tags present in the file.
  std::map<std::string, std::string> tags;
};

/// Read frame `frame` (0-based) of a single- or multi-frame DICOM file (any transfer
/// syntax GDCM decodes, JPEG Lossless included). Throws InputError without the path
/// (the caller adds it): not DICOM, colour pixels, a frame out of range.
XRayDicomRaw readXRayDicomFile(const std::string& path, int frame, const std::vector<std::string>& tagKeys);

} // namespace mtfn::itkbridge
