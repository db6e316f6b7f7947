// mtfn condition FRAME --layout LAYOUT --carm carm.json --out DIR: one grabbed monitor
// frame made ready for the engine (issue 12 item 6): the fluoroscopic region cropped, the
// SID and angles read by OCR into the C-arm, the crop decomposed into residual and
// artifact-free image, the fiducials detected on the residual; an overview of each step.
#include "CommandSupport.h"

#include "Case/FluoroDomain.h"
#include "Core/Error.h"
#include "Decomposition/DecompositionOverview.h"
#include "Decomposition/FluoroDecomposition.h"
#include "IO/AtomicFile.h"
#include "IO/CaseIO.h"
#include "IO/ImageIO.h"
#include "IO/JsonFields.h"
#include "IO/MonitorLayoutIO.h"
#include "Monitor/MonitorCrop.h"
#include "Monitor/OverlayReader.h"
#include "Monitor/ReadingCrossCheck.h"
#include "Pose/CArmPoseEstimator.h"

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include <chrono>
#include <filesystem>
#include <iostream>

namespace mtfn::cli {
namespace {

using jsonfields::toJsonOrNull;

struct ConditionOptions {
  std::string frame, layout, carm, fiducialFrame, out, tessdata, language = "eng";
  bool json = false;
};


void run(const ConditionOptions& o) {
  using Clock = std::chrono::steady_clock;
  auto ms = [](Clock::time_point a) { return 1e3 * std::chrono::duration<double>(Clock::now() - a).count(); };
  std::map<std::string, double> timing;
  const cv::Mat monitor = readMonitorFrame(o.frame);
  const MonitorLayout layout = readMonitorLayout(monitorLayoutPath(o.layout));
  CArmSpec carm = readCArm(o.carm);
  const FrameDefinition frame =
      readFrame(o.fiducialFrame.empty() ? resourcesDir() + "/Frames/MountingFrame19.frame.json" : o.fiducialFrame);
  std::vector<std::string> flags, notes;

  // 1. Crop.
  auto t = Clock::now();
  const MonitorCrop crop = cropForLayout(monitor, layout);
  if (!crop.found) {
    std::string why;
    for (const auto& f : crop.flags) why += " " + f;
    throw ProcessingError(o.frame + ": no fluoroscopic region found (" +
                          (why.empty() ? std::string(" no reason") : why) + " )");
  }
  const cv::Mat grey = croppedFluoro(monitor, crop);
  timing["crop"] = ms(t);
  for (const auto& f : crop.flags) flags.push_back("crop:" + f);

  // 2. OCR: the SID and angles update the C-arm (the last good value is held, flagged).
  t = Clock::now();
  OverlayReaderOptions ro;
  ro.tessdataDir = o.tessdata;
  ro.language = o.language;
  OverlayReader reader(ro);
  MonitorReading reading = reader.read(monitor, layout);
  timing["ocr"] = ms(t);
  if (reading.sidMm) carm.sid = *reading.sidMm;
  else notes.push_back("no SID read: carm.json's " + std::to_string(carm.sid) + " mm kept");
  if (carm.width != grey.cols || carm.height != grey.rows) {
    notes.push_back("carm.json's image_size " + std::to_string(carm.width) + "x" + std::to_string(carm.height) +
                    " replaced by the crop's " + std::to_string(grey.cols) + "x" + std::to_string(grey.rows));
    carm.width = grey.cols;
    carm.height = grey.rows;
    carm.principalPoint.reset();
  }
  // The monitor shows the display domain (8-bit grey, attenuation dark unless carm.json says otherwise).
  CArmSpec display = carm;
  display.intensity = CArmSpec::Intensity::Display;
  display.flip = CArmSpec::Flip::None;
  if (carm.intensity != CArmSpec::Intensity::Display) display.i0 = 255.0;
  cv::Mat L = toLineIntegral(grey, display, o.frame + " (cropped)");
  // Outside an image intensifier's circle: the field's median, so no edge is decomposed there.
  if (cv::countNonZero(crop.mask) < int(crop.mask.total())) {
    std::vector<float> inside;
    for (int y = 0; y < L.rows; ++y)
      for (int x = 0; x < L.cols; ++x)
        if (crop.mask.at<uchar>(y, x)) inside.push_back(L.at<float>(y, x));
    if (!inside.empty()) {
      std::nth_element(inside.begin(), inside.begin() + inside.size() / 2, inside.end());
      L.setTo(inside[inside.size() / 2], crop.mask == 0);
    }
  }

  // 3. Decomposition, seeded by the PnP pose when there is one.
  t = Clock::now();
  const CArmCamera cam = carm.camera();
  std::optional<CArmPoseEstimate> pose;
  try {
    pose = estimateCArmPose(L, cam, frame);
  } catch (const ProcessingError& e) { notes.push_back(std::string("no C-arm pose on the raw crop: ") + e.what()); }
  // The angles read are kept only where the pose agrees (a glyph misread alike in every
  // rendering is caught here); without a pose they stay unchecked.
  if (pose) {
    const ReadingCrossCheck cc = crossCheckAngles(reading, pose->FGToSource);
    for (const AngleCrossCheck* a : {&cc.primary, &cc.secondary})
      if (a->disagrees)
        notes.push_back(std::string(a == &cc.primary ? "primary" : "secondary") + " angle read " +
                        std::to_string(*a->readDeg) + " deg, the C-arm pose implies " + std::to_string(a->poseDeg) +
                        " deg: the reading is refused");
  } else if (reading.primaryDeg || reading.secondaryDeg) {
    notes.push_back("the angles read are not checked against a pose (no C-arm pose)");
  }
  flags.insert(flags.end(), reading.flags.begin(), reading.flags.end());
  if (reading.primaryDeg && reading.secondaryDeg)
    carm.angles = CArmSpec::Angles{*reading.primaryDeg, *reading.secondaryDeg};
  DecompositionOptions dopt =
      decompositionOptionsFor(cam, frame, pose ? std::optional<Mat4>(pose->FGToSource) : std::nullopt);
  FluoroDecomposition d;
  if (pose) {
    dopt.centrePriorPx = 0.5;
    dopt.radiusPrior = 0.02;
    d = decomposeFluoro(L, predictedFiducials(frame, cam, pose->FGToSource), SeedKind::Predicted, dopt);
  } else {
    d = decomposeFluoro(L, dopt);
  }
  timing["decompose"] = ms(t);
  for (const auto& f : d.flags) flags.push_back("decomposition:" + f);

  // 4. The fiducials detected on the residual.
  t = Clock::now();
  const std::vector<FiducialDetection> found = detectFiducials(L, dopt.detection, d.residual);
  timing["detect"] = ms(t);

  // Outputs.
  namespace fs = std::filesystem;
  fs::create_directories(o.out);
  const fs::path dir(o.out);
  writeImage(L, (dir / "fluoro.mha").string(), ImageDepth::Float32);
  writeImage(d.artifactFree, (dir / "artifact_free.mha").string(), ImageDepth::Float32);
  writeImage(d.residual, (dir / "residual.mha").string(), ImageDepth::Float32);
  CArmSpec outCarm = carm;
  outCarm.intensity = CArmSpec::Intensity::LineIntegral;
  writeCArm(outCarm, (dir / "carm.json").string());
  nlohmann::json fids = nlohmann::json::array();
  for (const FiducialDetection& f : found)
    fids.push_back({{"uv", {f.uv.x(), f.uv.y()}}, {"diameter_px", f.diameterPx}, {"strength", f.strength}});
  writeTextAtomically((dir / "fiducials.json").string(),
                      nlohmann::json({{"format", "mtfn-fiducials/1"}, {"fiducials", fids}}).dump(2) + "\n");
  // Overview: the monitor with the crop and the OCR regions, then the decomposition's panels.
  cv::Mat mon = monitor.channels() == 3 ? monitor.clone() : cv::Mat();
  if (mon.empty()) cv::cvtColor(monitorGrey(monitor), mon, cv::COLOR_GRAY2BGR);
  if (mon.depth() != CV_8U) mon.convertTo(mon, CV_8U, 1.0 / 257);
  cv::rectangle(mon, crop.rect, cv::Scalar(0, 200, 0), 2);
  for (const FieldReading& f : reading.fields)
    cv::rectangle(mon, f.region, f.valid ? cv::Scalar(255, 160, 0) : cv::Scalar(0, 0, 255), 2);
  const cv::Mat panels = decompositionOverview(L, d, 0.5);
  cv::Mat monSmall;
  cv::resize(mon, monSmall, cv::Size(int(std::lround(mon.cols * double(panels.rows) / mon.rows)), panels.rows), 0, 0,
             cv::INTER_AREA);
  cv::Mat overview;
  cv::hconcat(monSmall, panels, overview);
  writeColorImage(overview, (dir / "overview.png").string());

  double total = 0;
  for (const auto& [k, v] : timing) total += v;
  timing["total"] = total;
  nlohmann::json fields = nlohmann::json::array();
  for (const FieldReading& f : reading.fields)
    fields.push_back({{"name", f.name},
                      {"raw_text", f.rawText},
                      {"value", toJsonOrNull(f.value)},
                      {"valid", f.valid},
                      {"held", f.held},
                      {"flags", f.flags}});
  nlohmann::json j = {{"format", "mtfn-condition/1"},
                      {"crop", {crop.rect.x, crop.rect.y, crop.rect.width, crop.rect.height}},
                      {"sid_mm", toJsonOrNull(reading.sidMm)},
                      {"primary_deg", toJsonOrNull(reading.primaryDeg)},
                      {"secondary_deg", toJsonOrNull(reading.secondaryDeg)},
                      {"fields", fields},
                      {"fiducials_detected", found.size()},
                      {"fiducials_modelled", d.fiducials.size()},
                      {"coil_traces", d.coilTraces.size()},
                      {"pose", bool(pose)},
                      {"flags", flags},
                      {"notes", notes},
                      {"milliseconds", timing}};
  if (pose) j["fiducials_matched"] = pose->fiducialIds.size();
  writeTextAtomically((dir / "condition.json").string(), j.dump(2) + "\n");
  for (const auto& n : notes) log("note: " + n);
  if (o.json) {
    std::cout << j.dump() << "\n";
  } else {
    std::cout << "conditioned " << o.frame << ": crop " << crop.rect.width << "x" << crop.rect.height << " at ("
              << crop.rect.x << ", " << crop.rect.y << "), SID "
              << (reading.sidMm ? std::to_string(*reading.sidMm) + " mm" : std::string("(not read)")) << ", "
              << found.size() << " fiducials on the residual, " << d.coilTraces.size() << " coil stretches; " << total
              << " ms; written to " << o.out << "\n";
  }
  if (!reading.geometryValid() || std::any_of(d.flags.begin(), d.flags.end(), [](const std::string& f) {
        return f == "fiducial_inpainted" || f == "no_fiducials";
      }))
    setExitCode(Flagged);
}

void addConditionCommand(CLI::App& app) {
  auto o = std::make_shared<ConditionOptions>();
  auto* sub = app.add_subcommand("condition",
                                 "A grabbed monitor frame made ready: crop, OCR of SID and angles, decomposition, "
                                 "fiducials on the residual, overview (Docs/Decomposition.md)");
  sub->add_option("FRAME", o->frame, "the grabbed frame (PNG, JPEG, TIFF, BMP)")->required()->check(CLI::ExistingFile);
  sub->add_option("--layout", o->layout, "monitor layout JSON or a bundled layout's name")->required();
  sub->add_option("--carm", o->carm, "carm.json of this C-arm and zoom (monitor-pixel spacing)")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--frame", o->fiducialFrame, "frame.json (default: the bundled mounting frame)")
      ->check(CLI::ExistingFile);
  sub->add_option("-o,--out", o->out, "output folder")->required();
  sub->add_option("--tessdata", o->tessdata, "Tesseract's tessdata folder (default $TESSDATA_PREFIX, else Debian's)");
  sub->add_option("--language", o->language, "Tesseract language(s)")->capture_default_str();
  sub->add_flag("--json", o->json, "JSON on stdout");
  sub->callback([o] { run(*o); });
}

const CommandRegistration reg{"condition", &addConditionCommand};
} // namespace
} // namespace mtfn::cli
