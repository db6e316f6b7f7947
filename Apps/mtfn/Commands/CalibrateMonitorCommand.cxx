// mtfn calibrate-monitor: the monitor-pixel spacing of a C-arm in one zoom mode from a grabbed
// frame that shows the mounting frame's fiducials at a known SID, into carm.json
// (Logic/Monitor/MonitorSpacingCalibration.h, Docs/Monitor.md).
#include "CommandSupport.h"

#include "Core/Error.h"
#include "IO/CaseIO.h"
#include "IO/MonitorLayoutIO.h"
#include "Monitor/MonitorCrop.h"
#include "Monitor/MonitorSpacingCalibration.h"
#include "Monitor/OverlayReader.h"

#include <nlohmann/json.hpp>

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <filesystem>
#include <iostream>
#include <limits>

namespace mtfn::cli {
namespace {

struct CalibrateMonitorOptions {
  std::string frame, layout, frameDefinition, out, tessdata;
  double sid = 0;
  bool json = false;
};

void run(const CalibrateMonitorOptions& o) {
  const cv::Mat frame = readMonitorFrame(o.frame);
  MonitorLayout layout;
  if (!o.layout.empty()) layout = readMonitorLayout(monitorLayoutPath(o.layout));
  double sid = o.sid;
  std::string sidSource = "--sid";
  if (sid <= 0) {
    if (o.layout.empty()) throw InputError("give the SID with --sid, or a layout (--layout) to read it from the frame");
    OverlayReaderOptions ro;
    ro.tessdataDir = o.tessdata;
    OverlayReader reader(ro);
    const MonitorReading r = reader.read(frame, layout);
    const FieldReading* f = nullptr;
    for (const FieldReading& x : r.fields)
      if (x.kind == MonitorFieldKind::Sid) f = &x;
    if (!f || !f->valid)
      throw ProcessingError(o.frame + ": the SID could not be read validly from the frame (" +
                            (f ? "\"" + f->rawText + "\"" : std::string("no SID field in the layout")) +
                            "); give it with --sid");
    sid = *f->value;
    sidSource = "OCR \"" + f->rawText + "\"";
  }
  const MonitorCrop crop = o.layout.empty() ? findFluoroRegion(frame) : cropForLayout(frame, layout);
  if (!crop.found) {
    std::string why;
    for (const std::string& f : crop.flags) why += (why.empty() ? "" : ", ") + f;
    throw ProcessingError(o.frame + ": no fluoroscopic region found (" + why + ")");
  }
  // The picture as a line integral, -ln(I / I0), I0 its brightest pixel (display images are
  // attenuating dark); outside an intensifier's circle as unattenuated, so no edge is a blob.
  cv::Mat picture = croppedFluoro(frame, crop);
  double lo = 0, hi = 0;
  cv::minMaxLoc(picture, &lo, &hi, nullptr, nullptr, crop.mask);
  if (!(hi > lo)) throw ProcessingError(o.frame + ": the fluoroscopic picture is uniform");
  picture.setTo(hi, crop.mask == 0);
  cv::Mat L;
  cv::log(cv::max(picture, 0.5) / hi, L);
  L = -L;
  const FrameDefinition def =
      readFrame(o.frameDefinition.empty() ? resourcesDir() + "/Frames/MountingFrame19.frame.json" : o.frameDefinition);
  const MonitorSpacingCalibration c = calibrateMonitorPixelSpacing(L, sid, def);
  CArmSpec carm = monitorCArm(c, picture.size(), sid);
  writeCArm(carm, o.out);
  for (const std::string& n : c.notes) log(n);
  nlohmann::json j = {{"frame", o.frame},
                      {"sid_mm", sid},
                      {"sid_from", sidSource},
                      {"fluoro_region", {crop.rect.x, crop.rect.y, crop.rect.width, crop.rect.height}},
                      {"pixel_spacing_mm", {c.pixelSpacing.x(), c.pixelSpacing.y()}},
                      {"relative_sd", std::isfinite(c.relativeSd) ? nlohmann::json(c.relativeSd) : nlohmann::json()},
                      {"fiducials", c.fiducials},
                      {"dlt_rms_px", c.dltRmsPx},
                      {"dlt_principal_point_px", {c.principalPoint.x(), c.principalPoint.y()}},
                      {"carm", o.out},
                      {"notes", c.notes}};
  std::cout << (o.json ? j.dump() : j.dump(2)) << "\n";
}

void addCalibrateMonitorCommand(CLI::App& app) {
  auto o = std::make_shared<CalibrateMonitorOptions>();
  auto* sub = app.add_subcommand("calibrate-monitor",
                                 "Monitor-pixel spacing (mm per monitor px at the detector) from a grabbed frame that "
                                 "shows the mounting frame's fiducials at a known SID, into carm.json");
  sub->add_option("FRAME", o->frame, "the grabbed frame (PNG, JPEG, TIFF, BMP; grey or colour)")->required();
  sub->add_option("--sid", o->sid, "SID while the frame was grabbed, mm (default: read by OCR with --layout)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--layout", o->layout, "monitor layout JSON or a bundled layout's name (fluoro region, SID field)");
  sub->add_option("--frame-definition", o->frameDefinition,
                  "the mounting frame's frame.json (default Resources/Frames/MountingFrame19.frame.json)");
  sub->add_option("--out", o->out, "carm.json to write")->required();
  sub->add_option("--tessdata", o->tessdata, "Tesseract's tessdata folder (default $TESSDATA_PREFIX, else Debian's)");
  sub->add_flag("--json", o->json, "one JSON line on stdout");
  sub->callback([o] { run(*o); });
}

const CommandRegistration reg{"calibrate-monitor", &addCalibrateMonitorCommand};
} // namespace
} // namespace mtfn::cli
