// mtfn navigate: live navigation from an OpenIGTLink server (PlusServer or `mtfn serve`):
// the needle on the last X-ray shot (Eq. 1) and in the CT (Eq. 2) with slices through its
// tip, written as overlay and reslice PNGs, a pose log, a registration report and a
// tip-path plot (Docs/Navigation.md). --record keeps every received message as a Plus
// sequence file. The run itself is LiveNavigation.h's, shared with the demo.
#include "CommandSupport.h"
#include "LiveNavigation.h"

#include "Core/Error.h"
#include "IO/CalibrationFiles.h"
#include "IO/CaseIO.h"
#include "IO/JsonFields.h"
#include "IO/MonitorLayoutIO.h"
#include "IO/VolumeIO.h"

#include <nlohmann/json.hpp>

#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <iostream>

namespace mtfn::cli {
namespace {

struct NavigateOptions {
  std::string host = "127.0.0.1", ct, frame, calibration, carm, init, tipCalibration, layout, record, out, truth;
  int port = 18944;
  std::string tool = "NeedleToTracker", reference = "ReferenceToTracker", image = "Image_Reference", projection = "dlt";
  std::vector<double> target;
  int stopAfterSettled = 0, warmThreads = NavigationConfig().warmThreads;
  double duration = 10, idleStop = 0, gamma = 1, i0 = 255, timeOffset = 0, overlayEvery = 1.0;
  bool json = false;
};

std::atomic<bool> g_stop{false};
extern "C" void onNavigateSignal(int) { g_stop = true; }

std::string fixed(double x, int digits) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", digits, x);
  return b;
}

void printShots(const LiveNavigationSummary& s, const std::string& indent) {
  for (const ShotReport& r : s.shots) {
    std::cout << indent << "shot " << r.index << ": " << r.fiducials << " fiducials, PnP " << fixed(r.pnpRmsPx, 2)
              << " px";
    if (r.registered)
      std::cout << ", registration " << (r.warmStart ? "warm" : "cold") << " cost " << fixed(r.cost, 3) << " in "
                << fixed(r.seconds, 2) << " s (shot -> ready " << fixed(r.shotToReadySeconds, 2) << " s)";
    if (r.cancelled) std::cout << ", cancelled by a newer shot";
    for (const auto& f : r.flags) std::cout << " [" << f << "]";
    std::cout << "\n";
  }
}

void run(const NavigateOptions& o) {
  if (!o.target.empty() && o.target.size() != 3) throw InputError("--target needs X Y Z");
  LiveNavigationRequest q;
  q.host = o.host;
  q.port = o.port;
  q.image = o.image;
  q.tool = o.tool;
  q.reference = o.reference;
  q.out = o.out;
  q.record = o.record;
  q.duration = o.duration;
  q.idleStop = o.idleStop;
  q.stopAfterSettled = o.stopAfterSettled;
  q.overlayEvery = o.overlayEvery;
  NavigationConfig& cfg = q.config;
  cfg.carm = readCArm(o.carm);
  cfg.frame = readFrame(o.frame);
  cfg.trackerToFG = readTrackerCalibration(o.calibration).trackerToFG;
  if (!o.init.empty()) cfg.initialPatientToFG = readInitPose(o.init);
  if (!o.tipCalibration.empty()) {
    const Mat4 tip = readToolCalibration(o.tipCalibration).tipToTool;
    cfg.tipInTool = tip.topRightCorner<3, 1>();
    cfg.shaftInTool = transformPoint(tip, Vec3(0, 0, 50));
  }
  if (!o.target.empty()) cfg.target = Vec3(o.target[0], o.target[1], o.target[2]);
  cfg.monitorGamma = o.gamma;
  cfg.monitorI0 = o.i0;
  cfg.trackerTimeOffset = o.timeOffset;
  cfg.pnpProjection = o.projection == "pnp";
  cfg.warmThreads = o.warmThreads;
  if (!o.layout.empty()) cfg.layout = readMonitorLayout(o.layout);
  if (!o.truth.empty()) q.truth = readSessionTruth(o.truth);
  if (!o.ct.empty()) {
    ScopedTimer t("read CT " + o.ct);
    q.ct = std::make_shared<const VolumeF>(readVolume(o.ct));
  }
  g_stop = false;
  q.stop = &g_stop;
  std::signal(SIGINT, onNavigateSignal);
  std::signal(SIGTERM, onNavigateSignal);
  LiveNavigationSummary s;
  try {
    s = navigateLive(q);
  } catch (...) {
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
    throw;
  }
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);

  if (o.json) {
    std::cout << jsonfields::readJsonFile(s.report).dump() << std::endl;
  } else {
    std::cout << "navigated " << s.toolUpdates << " tool updates, " << s.shots.size() << " shot(s)\n";
    printShots(s, "  ");
    std::cout << "  latency read -> Eq. 1/Eq. 2 updated: p50 " << fixed(s.latencyMs.p50, 3) << " ms, p99 "
              << fixed(s.latencyMs.p99, 3) << " ms, max " << fixed(s.latencyMs.max, 3) << " ms (" << s.latencyMs.n
              << "); during a registration p50 " << fixed(s.latencyBusyMs.p50, 3) << " ms, p99 "
              << fixed(s.latencyBusyMs.p99, 3) << " ms, max " << fixed(s.latencyBusyMs.max, 3) << " ms ("
              << s.latencyBusyMs.n << ")\n";
    if (q.truth)
      std::cout << "  tip error against the truth: 3D (Eq. 2) p50 " << fixed(s.tipError3dMm.p50, 3) << " mm, max "
                << fixed(s.tipError3dMm.max, 3) << " mm (" << s.tipError3dMm.n << "); 2D (Eq. 1) p50 "
                << fixed(s.tipError2dPx.p50, 2) << " px = " << fixed(s.tipError2dMm.p50, 3)
                << " mm at the detector, max " << fixed(s.tipError2dPx.max, 2) << " px (" << s.tipError2dPx.n
                << "); Eq. 1 mean " << fixed(s.tipError2dMm.mean, 3) << " mm: the pose's share "
                << fixed(s.tipError2dPoseMm.mean, 3) << " mm, the calibration's "
                << fixed(s.tipError2dCalibrationMm.mean, 3) << " mm; the pose on the roadmap experiment's needles "
                << fixed(s.roadmapGridPoseMm.mean, 3) << " mm\n";
    std::cout << "  wrote " << s.poseLog << ", " << s.report << ", " << s.plot << ", overlays/ (" << s.overlays
              << "), reslices/ (" << s.reslices.size() << ")"
              << (o.record.empty() ? "" : ", " + o.record + " (" + std::to_string(s.recordedMessages) + " messages)")
              << "\n";
  }
  if (s.toolUpdates == 0)
    throw ProcessingError("no " + o.tool + " transform arrived from " + o.host + ":" + std::to_string(o.port));
  if (!s.finalFlags.empty() && s.finalFlags != std::vector<std::string>{"stale_tool"}) setExitCode(Flagged);
}

void addNavigateCommand(CLI::App& app) {
  auto o = std::make_shared<NavigateOptions>();
  auto* cmd = app.add_subcommand(
      "navigate",
      "Live navigation from an OpenIGTLink server: the needle on the last X-ray shot (Eq. 1) and in the "
      "CT (Eq. 2), overlay and reslice PNGs, a pose log and a registration report (Docs/Navigation.md)");
  cmd->add_option("--host", o->host, "Server address")->capture_default_str();
  cmd->add_option("--port", o->port, "Server port")->capture_default_str();
  cmd->add_option("--ct", o->ct, "Patient CT (HU); without it Eq. 2 uses --init as the patient pose")
      ->check(CLI::ExistingFile);
  cmd->add_option("--frame", o->frame, "Mounting-frame definition (frame.json)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--calibration", o->calibration, "Tracker calibration TrackerToFG.json")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--carm", o->carm, "C-arm geometry of the fluoro image (carm.json: image size, pixel spacing, SID)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--init", o->init, "The registration's first start T_Patient^FG (init.json)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--tip-calibration", o->tipCalibration,
                  "Needle tip calibration (default: the tip at the sensor origin, shaft along +z)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--layout", o->layout, "Monitor layout: crop the fluoro region, read the SID")
      ->check(CLI::ExistingFile);
  cmd->add_option("--tool", o->tool, "Navigated tool's transform")->capture_default_str();
  cmd->add_option("--reference", o->reference, "Reference sensor on the frame")->capture_default_str();
  cmd->add_option("--image", o->image, "Image device")->capture_default_str();
  cmd->add_option("--projection", o->projection,
                  "Eq. 1 through the DLT's P (absorbs a misread SID) or K [R|t] of the PnP pose (better when the "
                  "SID is trusted)")
      ->capture_default_str()
      ->check(CLI::IsMember({"dlt", "pnp"}));
  cmd->add_option("--target", o->target, "Planned target X Y Z (CT LPS mm)")->expected(3);
  cmd->add_option("--monitor-gamma", o->gamma, "Monitor display gamma: line integral = -ln(v / i0) / gamma")
      ->capture_default_str();
  cmd->add_option("--monitor-i0", o->i0, "Monitor grey of no attenuation")->capture_default_str();
  cmd->add_option("--time-offset", o->timeOffset, "s added to tracker timestamps to match the image's")
      ->capture_default_str();
  cmd->add_option("--record", o->record, "Save everything received as a Plus sequence (.igs.mha)");
  cmd->add_option("--truth", o->truth, "session.json of a simulated session: errors against its truth in the log");
  cmd->add_option("--duration", o->duration, "Seconds to navigate, at most")->capture_default_str();
  cmd->add_option("--idle-stop", o->idleStop,
                  "Stop once nothing arrived for this many seconds after the stream started (0: never)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--stop-after-settled", o->stopAfterSettled,
                  "Stop after this many tool updates on a registered shot with no registration pending (with "
                  "mtfn serve --loop: covers the path however long the first registration takes; 0: never)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--overlay-every", o->overlayEvery, "Seconds between overlay PNGs")->capture_default_str();
  cmd->add_option("--warm-threads", o->warmThreads,
                  "Threads of a warm re-registration, 1 or 2 (2: each DRR in halves on the worker and a helper; 0: 2 "
                  "with at least 3 cores, else 1; the cold first one runs on one)")
      ->capture_default_str()
      ->check(CLI::Range(0, 2));
  cmd->add_option("--out", o->out, "Output folder")->required();
  cmd->add_flag("--json", o->json, "The report as one JSON line on stdout");
  cmd->callback([o] { run(*o); });
}

const CommandRegistration reg{"navigate", &addNavigateCommand};
} // namespace
} // namespace mtfn::cli
