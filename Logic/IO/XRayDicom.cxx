#include "IO/XRayDicom.h"

#include "Core/Error.h"
#include "IO/XRayDicomBridge.h"

#include <cmath>
#include <sstream>

namespace mtfn {
namespace {

const char* const kSid = "0018|1110";
const char* const kSod = "0018|1111";
const char* const kImagerSpacing = "0018|1164";
const char* const kPixelSpacing = "0028|0030";
const char* const kPrimary = "0018|1510";
const char* const kSecondary = "0018|1511";
const char* const kIntensifier = "0018|1162";
const char* const kMagnification = "0018|1114";
const char* const kPrimaryIncrement = "0018|1520";
const char* const kSecondaryIncrement = "0018|1521";
const char* const kModality = "0008|0060";
const char* const kPhotometric = "0028|0004";
const char* const kTransferSyntax = "0002|0010";

/// The numbers of a DICOM DS/IS value ("0.39\0.39"); a value that is not numeric is an
/// InputError naming the tag.
std::vector<double> numbers(const std::string& value, const std::string& tagName, const std::string& path) {
  std::vector<double> out;
  std::stringstream s(value);
  for (std::string part; std::getline(s, part, '\\');) {
    const auto b = part.find_first_not_of(' ');
    if (b == std::string::npos) continue;
    try {
      size_t used = 0;
      const double v = std::stod(part.substr(b), &used);
      if (part.find_first_not_of(' ', b + used) != std::string::npos || !std::isfinite(v))
        throw std::invalid_argument(part);
      out.push_back(v);
    } catch (const std::exception&) {
      throw InputError(path + ": " + tagName + " holds \"" + value + "\", not a number");
    }
  }
  return out;
}

using Tags = std::map<std::string, std::string>;

std::optional<double> scalarTag(const Tags& tags, const char* key, const std::string& tagName,
                                const std::string& path) {
  const auto it = tags.find(key);
  if (it == tags.end() || it->second.empty()) return std::nullopt;
  const std::vector<double> v = numbers(it->second, tagName, path);
  if (v.empty()) return std::nullopt;
  return v.front();
}

std::optional<Vec2> spacingTag(const Tags& tags, const char* key, const std::string& tagName, const std::string& path) {
  const auto it = tags.find(key);
  if (it == tags.end() || it->second.empty()) return std::nullopt;
  const std::vector<double> v = numbers(it->second, tagName, path);
  if (v.size() != 2 || !(v[0] > 0) || !(v[1] > 0))
    throw InputError(path + ": " + tagName + " must hold two positive numbers (row \\ column spacing, mm), got \"" +
                     it->second + "\"");
  return Vec2(v[1], v[0]); // stored row spacing (s_v) first
}

std::string textTag(const Tags& tags, const char* key) {
  const auto it = tags.find(key);
  return it == tags.end() ? "" : it->second;
}

} // namespace

XRayDicomGeometry xrayGeometryFromTags(int columns, int rows, int frames,
                                       const std::map<std::string, std::string>& tags, const std::string& path) {
  XRayDicomGeometry g;
  g.width = columns;
  g.height = rows;
  g.frames = frames;
  g.modality = textTag(tags, kModality);
  g.photometric = textTag(tags, kPhotometric);
  g.transferSyntax = textTag(tags, kTransferSyntax);
  g.sid = scalarTag(tags, kSid, "DistanceSourceToDetector (0018,1110)", path);
  g.sod = scalarTag(tags, kSod, "DistanceSourceToPatient (0018,1111)", path);
  g.imagerPixelSpacing = spacingTag(tags, kImagerSpacing, "ImagerPixelSpacing (0018,1164)", path);
  g.pixelSpacing = spacingTag(tags, kPixelSpacing, "PixelSpacing (0028,0030)", path);
  g.primaryDeg = scalarTag(tags, kPrimary, "PositionerPrimaryAngle (0018,1510)", path);
  g.secondaryDeg = scalarTag(tags, kSecondary, "PositionerSecondaryAngle (0018,1511)", path);
  g.intensifierSize = scalarTag(tags, kIntensifier, "IntensifierSize (0018,1162)", path);
  g.magnification = scalarTag(tags, kMagnification, "EstimatedRadiographicMagnificationFactor (0018,1114)", path);
  g.perFrameAngles = tags.count(kPrimaryIncrement) || tags.count(kSecondaryIncrement);
  return g;
}

XRayDicomFrame readXRayDicom(const std::string& path, int frame) {
  itkbridge::XRayDicomRaw raw;
  try {
    raw = itkbridge::readXRayDicomFile(
        path, frame,
        {kSid, kSod, kImagerSpacing, kPixelSpacing, kPrimary, kSecondary, kIntensifier, kMagnification,
         kPrimaryIncrement, kSecondaryIncrement, kModality, kPhotometric, kTransferSyntax});
  } catch (const InputError& e) { throw InputError(path + ": " + e.what()); }
  XRayDicomFrame f;
  f.geometry = xrayGeometryFromTags(raw.columns, raw.rows, raw.frames, raw.tags, path);
  f.image = cv::Mat(raw.rows, raw.columns, CV_32F);
  std::copy(raw.pixels.begin(), raw.pixels.end(), f.image.ptr<float>());
  return f;
}

CArmSpec carmFromDicom(const XRayDicomGeometry& g, const CArmFromDicomOptions& o, const std::string& path,
                       std::vector<std::string>* notes) {
  auto note = [&](const std::string& s) {
    if (notes) notes->push_back(s);
  };
  std::vector<std::string> missing;
  if (!g.sid && !o.sid) missing.push_back("DistanceSourceToDetector (0018,1110) (or give --sid)");
  if (!g.imagerPixelSpacing && !o.pixelSpacing) {
    std::string m = "ImagerPixelSpacing (0018,1164) (or give --pixel-spacing";
    if (g.pixelSpacing)
      m += "; PixelSpacing (0028,0030) is present but is not substituted: it may be calibrated at the patient";
    if (g.intensifierSize) m += "; IntensifierSize (0018,1162) is the field diameter, not a pixel spacing";
    missing.push_back(m + ")");
  }
  if (!missing.empty()) {
    std::string s = path + ": no C-arm geometry: missing ";
    for (size_t i = 0; i < missing.size(); ++i) s += (i ? " and " : "") + missing[i];
    throw InputError(s);
  }
  if (o.pixelSpacing && !(*o.pixelSpacing > 0 && std::isfinite(*o.pixelSpacing)))
    throw InputError("--pixel-spacing must be a positive number of mm");
  if (o.sid && !(*o.sid > 0 && std::isfinite(*o.sid))) throw InputError("--sid must be a positive number of mm");

  if (g.width <= 0 || g.height <= 0)
    throw InputError(path + ": the image has " + std::to_string(g.width) + " columns and " + std::to_string(g.height) +
                     " rows (Columns (0028,0011), Rows (0028,0010)): no detector size");
  CArmSpec c;
  c.width = g.width;
  c.height = g.height;
  if (o.pixelSpacing) {
    c.pixelSpacing = Vec2(*o.pixelSpacing, *o.pixelSpacing);
    if (g.imagerPixelSpacing) note("--pixel-spacing overrides the file's ImagerPixelSpacing (0018,1164)");
  } else {
    c.pixelSpacing = *g.imagerPixelSpacing;
  }
  c.sid = o.sid ? *o.sid : *g.sid;
  if (o.sid && g.sid) note("--sid overrides the file's DistanceSourceToDetector (0018,1110)");
  if (!(c.sid > 0)) throw InputError(path + ": DistanceSourceToDetector (0018,1110) must be > 0 mm");
  if (g.sod) {
    if (*g.sod > 0 && *g.sod < c.sid) c.sod = *g.sod;
    else note("DistanceSourceToPatient (0018,1111) is not between 0 and the SID: left out");
  }
  if (g.primaryDeg && g.secondaryDeg) c.angles = CArmSpec::Angles{*g.primaryDeg, *g.secondaryDeg};
  else if (g.primaryDeg || g.secondaryDeg)
    note("only one positioner angle (0018,1510/1511) is present: angles left out");
  if (g.perFrameAngles && c.angles)
    note("the file has per-frame angle increments (0018,1520/1521); carm.json carries the base angles");
  c.intensity = CArmSpec::Intensity::Display;
  // X-ray viewers show attenuation dark; MONOCHROME1 is displayed inverted (its lowest value
  // white), so there attenuation is stored as high values.
  c.polarity =
      g.photometric == "MONOCHROME1" ? CArmSpec::Polarity::AttenuatingBright : CArmSpec::Polarity::AttenuatingDark;
  return c;
}

} // namespace mtfn
