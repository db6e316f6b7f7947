// DICOM X-ray geometry (IO/XRayDicom): xrayGeometryFromTags, then carmFromDicom, the part of
// `mtfn carm-from-dicom` after GDCM has decoded the file (GDCM's own parser is a third-party
// library, not fuzzed here). The input is text:
//   line 1     columns rows frames
//   then       gggg|eeee=value      a tag as GDCM names it, its value as stored
//              --sid=X, --pixel-spacing=X   the command's options
#include "FuzzTarget.h"
#include "IO/XRayDicom.h"

#include <cmath>
#include <map>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::istringstream in(mtfn::fuzz::text(data, size));
  int columns = 0, rows = 0, frames = 0;
  {
    std::string first;
    std::getline(in, first);
    std::istringstream s(first);
    s >> columns >> rows >> frames;
  }
  std::map<std::string, std::string> tags;
  mtfn::CArmFromDicomOptions options;
  for (std::string line; std::getline(in, line);) {
    const auto eq = line.find('=');
    if (eq == std::string::npos) continue;
    const std::string key = line.substr(0, eq), value = line.substr(eq + 1);
    if (key == "--sid") options.sid = std::strtod(value.c_str(), nullptr);
    else if (key == "--pixel-spacing") options.pixelSpacing = std::strtod(value.c_str(), nullptr);
    else tags[key] = value;
  }
  mtfn::XRayDicomGeometry g;
  if (!mtfn::fuzz::returnsOrInputError("xrayGeometryFromTags",
                                       [&] { g = mtfn::xrayGeometryFromTags(columns, rows, frames, tags, "x.dcm"); }))
    return 0;
  std::vector<std::string> notes;
  mtfn::CArmSpec c;
  if (mtfn::fuzz::returnsOrInputError("carmFromDicom", [&] { c = mtfn::carmFromDicom(g, options, "x.dcm", &notes); })) {
    mtfn::fuzz::require(c.width > 0 && c.height > 0, "carmFromDicom", "a positive image size");
    mtfn::fuzz::require(c.sid > 0 && std::isfinite(c.sid), "carmFromDicom", "sid finite and > 0");
    mtfn::fuzz::require(c.pixelSpacing.minCoeff() > 0 && c.pixelSpacing.allFinite(), "carmFromDicom",
                        "pixel spacing finite and > 0");
    mtfn::fuzz::require(!c.sod || (*c.sod > 0 && *c.sod < c.sid), "carmFromDicom", "0 < sod < sid");
    mtfn::fuzz::require(!c.angles || (std::isfinite(c.angles->primary) && std::isfinite(c.angles->secondary)),
                        "carmFromDicom", "finite angles");
  }
  return 0;
}
