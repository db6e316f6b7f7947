// mtfn carm-from-dicom: a DICOM X-ray image's acquisition geometry as carm.json, and the
// frame as an image.
#include "CommandSupport.h"

#include "Core/Error.h"
#include "IO/CaseIO.h"
#include "IO/FileName.h"
#include "IO/ImageIO.h"
#include "IO/JsonFields.h"
#include "IO/XRayDicom.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <iostream>

namespace mtfn::cli {
namespace {

using jsonfields::toJsonOrNull;

struct CarmFromDicomOptions {
  std::string file, out, image;
  int frame = 0;
  double pixelSpacing = 0, sid = 0;
  bool json = false;
};


void run(const CarmFromDicomOptions& o) {
  const XRayDicomFrame f = readXRayDicom(o.file, o.frame);
  mtfn::CArmFromDicomOptions co;
  if (o.pixelSpacing != 0) co.pixelSpacing = o.pixelSpacing;
  if (o.sid != 0) co.sid = o.sid;
  std::vector<std::string> notes;
  const CArmSpec carm = carmFromDicom(f.geometry, co, o.file, &notes);
  writeCArm(carm, o.out);
  if (!o.image.empty()) {
    ImageDepth depth = ImageDepth::Float32;
    if (!hasExtension(o.image, ".mha") && !hasExtension(o.image, ".mhd")) {
      double lo = 0, hi = 0;
      cv::minMaxLoc(f.image, &lo, &hi);
      if (lo < 0 || hi > 65535)
        throw InputError(o.image + ": the frame's values (" + std::to_string(lo) + " to " + std::to_string(hi) +
                         ") do not fit PNG/TIFF; write .mha");
      depth = hi <= 255 ? ImageDepth::UInt8 : ImageDepth::UInt16;
    }
    writeImage(f.image, o.image, depth);
  }
  for (const std::string& n : notes) log(n);
  const XRayDicomGeometry& g = f.geometry;
  nlohmann::json j = {{"file", o.file},
                      {"frame", o.frame},
                      {"frames", g.frames},
                      {"image_size", {g.width, g.height}},
                      {"modality", g.modality},
                      {"photometric", g.photometric},
                      {"transfer_syntax", g.transferSyntax},
                      {"sid_mm", toJsonOrNull(g.sid)},
                      {"sod_mm", toJsonOrNull(g.sod)},
                      {"imager_pixel_spacing_mm", toJsonOrNull(g.imagerPixelSpacing)},
                      {"pixel_spacing_mm", toJsonOrNull(g.pixelSpacing)},
                      {"primary_deg", toJsonOrNull(g.primaryDeg)},
                      {"secondary_deg", toJsonOrNull(g.secondaryDeg)},
                      {"intensifier_size_mm", toJsonOrNull(g.intensifierSize)},
                      {"magnification", toJsonOrNull(g.magnification)},
                      {"carm", o.out},
                      {"notes", notes}};
  if (!o.image.empty()) j["image"] = o.image;
  std::cout << (o.json ? j.dump() : j.dump(2)) << "\n";
}

void addCarmFromDicomCommand(CLI::App& app) {
  auto o = std::make_shared<CarmFromDicomOptions>();
  auto* sub = app.add_subcommand(
      "carm-from-dicom", "carm.json from a DICOM X-ray image's geometry tags (XA/RF, multi-frame, JPEG Lossless)");
  sub->add_option("FILE", o->file, "the DICOM file")->required();
  sub->add_option("--frame", o->frame, "frame of a multi-frame file, 0-based")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--pixel-spacing", o->pixelSpacing,
                  "mm per pixel at the detector, when ImagerPixelSpacing (0018,1164) is absent (or to override it)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--sid", o->sid, "mm, when DistanceSourceToDetector (0018,1110) is absent (or to override it)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--out", o->out, "carm.json to write")->required();
  sub->add_option("--image", o->image, "write the frame too (.png/.tif 8 or 16 bit by its values, .mha float)");
  sub->add_flag("--json", o->json, "one JSON line on stdout");
  sub->callback([o] { run(*o); });
}

const CommandRegistration reg{"carm-from-dicom", &addCarmFromDicomCommand};
} // namespace
} // namespace mtfn::cli
