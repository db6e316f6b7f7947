#pragma once
// DICOM X-ray images (XA, RF, DX, CR; single- and multi-frame; JPEG Lossless and the other
// transfer syntaxes GDCM decodes) and their acquisition geometry, into the project's carm.json.
#include "Case/CaseData.h"

#include <opencv2/core.hpp>

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace mtfn {

/// The geometry tags of an X-ray DICOM file, as stored (absent when the file lacks them).
struct XRayDicomGeometry {
  int width = 0, height = 0, frames = 0; ///< Columns, Rows, Number of Frames
  std::string modality, photometric, transferSyntax;
  std::optional<double> sid; ///< DistanceSourceToDetector (0018,1110), mm
  std::optional<double> sod; ///< DistanceSourceToPatient (0018,1111), mm
  /// ImagerPixelSpacing (0018,1164) as [s_u, s_v] mm (the file stores row spacing first,
  /// i.e. s_v \ s_u): at the detector's front plane, what carm.json needs.
  std::optional<Vec2> imagerPixelSpacing;
  std::optional<Vec2> pixelSpacing;      ///< PixelSpacing (0028,0030) as [s_u, s_v]; reported, never used for carm.json
  std::optional<double> primaryDeg;      ///< PositionerPrimaryAngle (0018,1510), LAO > 0
  std::optional<double> secondaryDeg;    ///< PositionerSecondaryAngle (0018,1511), CRA > 0
  std::optional<double> intensifierSize; ///< IntensifierSize (0018,1162), mm
  std::optional<double> magnification;   ///< EstimatedRadiographicMagnificationFactor (0018,1114)
  bool perFrameAngles = false;           ///< PositionerPrimary/SecondaryAngleIncrement (0018,1520/1521) present
};

struct XRayDicomFrame {
  XRayDicomGeometry geometry;
  cv::Mat image; ///< CV_32F, the stored values of the frame (rescale applied), row 0 first
};

/// The geometry from the header tags as GDCM names them ("0018|1110" -> the value as stored,
/// trimmed; only those present) and the image size: the part of readXRayDicom after the file
/// is decoded. InputError naming `path` and the tag for a malformed value.
XRayDicomGeometry xrayGeometryFromTags(int columns, int rows, int frames,
                                       const std::map<std::string, std::string>& tags, const std::string& path);

/// Read frame `frame` (0-based) and the geometry tags. Errors: InputError naming the path
/// (not DICOM, colour, frame out of range, a malformed geometry tag naming the tag).
XRayDicomFrame readXRayDicom(const std::string& path, int frame = 0);

struct CArmFromDicomOptions {
  std::optional<double>
      pixelSpacing;          ///< mm per pixel (isotropic), used when ImagerPixelSpacing is absent or to override it
  std::optional<double> sid; ///< mm, used when DistanceSourceToDetector is absent or to override it
};

/// carm.json from the geometry: image_size, pixel_spacing = ImagerPixelSpacing (or the
/// option), sid, sod (when < sid), angles (when both are present), a display image whose
/// polarity follows the photometric interpretation. A missing SID or ImagerPixelSpacing
/// without the option is an InputError naming the tag(s); PixelSpacing (0028,0030), the
/// intensifier size and the magnification factor are never substituted. `notes` receives
/// what a user should know (an option overriding a tag, per-frame angles not applied).
CArmSpec carmFromDicom(const XRayDicomGeometry& g, const CArmFromDicomOptions& options, const std::string& path,
                       std::vector<std::string>* notes = nullptr);

} // namespace mtfn
