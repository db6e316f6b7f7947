// mtfn condition FRAME --layout LAYOUT --carm carm.json --out DIR: one grabbed monitor
// frame made ready for the engine (issue 12 item 6). The chain (crop, OCR, the pose's
// cross-check, decomposition, detection on the residual) is the engine's
// conditionMonitorFrame (Conditioning/MonitorConditioning.h); here: the files read, the
// outputs and an overview of each step written.
#include "CommandSupport.h"

#include "Conditioning/MonitorConditioning.h"
#include "Core/Error.h"
#include "Decomposition/DecompositionOverview.h"
#include "Decomposition/FluoroDecomposition.h"
#include "IO/AtomicFile.h"
#include "IO/CaseIO.h"
#include "IO/ImageIO.h"
#include "IO/JsonFields.h"
#include "IO/MonitorLayoutIO.h"

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include <filesystem>
#include <iostream>
#include <map>

namespace mtfn::cli {
namespace {

using jsonfields::toJsonOrNull;

struct ConditionOptions {
  std::string frame, layout, carm, fiducialFrame, out, tessdata, language = "eng";
  bool json = false;
};


void run(const ConditionOptions& o) {
  const cv::Mat monitor = readMonitorFrame(o.frame);
  const MonitorLayout layout = readMonitorLayout(monitorLayoutPath(o.layout));
  const CArmSpec carm = readCArm(o.carm);
  const FrameDefinition frame =
      readFrame(o.fiducialFrame.empty() ? resourcesDir() + "/Frames/MountingFrame19.frame.json" : o.fiducialFrame);
  OverlayReaderOptions ro;
  ro.tessdataDir = o.tessdata;
  ro.language = o.language;
  OverlayReader reader(ro);
  ConditionedFrame c;
  try {
    c = conditionMonitorFrame(monitor, layout, carm, frame, reader);
  } catch (const ProcessingError& e) { throw ProcessingError(o.frame + ": " + e.what()); }
  const MonitorCrop& crop = c.input.crop;
  const MonitorReading& reading = c.input.reading;
  const cv::Mat& L = c.input.lineIntegral;
  const FluoroDecomposition& d = c.decomposition;
  const std::vector<FiducialDetection>& found = c.fiducials;
  const std::optional<CArmPoseEstimate>& pose = c.pose;
  const std::vector<std::string>& flags = c.flags;
  const std::vector<std::string>& notes = c.notes;
  std::map<std::string, double> timing, cpu;
  for (const StepTime& st : c.timing) timing[st.step] = st.wallMs, cpu[st.step] = st.cpuMs;

  // Outputs.
  namespace fs = std::filesystem;
  fs::create_directories(o.out);
  const fs::path dir(o.out);
  writeImage(L, (dir / "fluoro.mha").string(), ImageDepth::Float32);
  writeImage(d.artifactFree, (dir / "artifact_free.mha").string(), ImageDepth::Float32);
  writeImage(d.residual, (dir / "residual.mha").string(), ImageDepth::Float32);
  CArmSpec outCarm = c.input.carm;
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
                      {"milliseconds", timing},
                      {"cpu_milliseconds", cpu}};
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
  if (c.flagged()) setExitCode(Flagged);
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
