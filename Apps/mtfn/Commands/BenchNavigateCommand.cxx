// mtfn bench navigate: the live navigation's figures on a simulated session replayed over
// loopback (Docs/Navigation.md): the latency from a transform's last byte read to Eq. 1 and
// Eq. 2 updated, idle and while a registration runs; the warm re-registration after a C-arm
// move with the patient still (shot on the monitor -> its registration in use); and the
// client's reconnection after a server restart. Figures only, never pass/fail.
#include "BackgroundReplay.h"
#include "BenchSupport.h"
#include "CommandSupport.h"
#include "LiveNavigation.h"
#include "SessionSimulation.h"

#include "Core/Error.h"
#include "IO/CalibrationFiles.h"
#include "IO/CaseIO.h"
#include "IO/VolumeIO.h"
#include "OpenIGTLink/IgtlClient.h"
#include "OpenIGTLink/IgtlServer.h"
#include "OpenIGTLink/MessageContent.h"
#include "OpenIGTLink/MessageHeader.h"
#include "Phantom/PhantomGenerator.h"

#include <nlohmann/json.hpp>

#include <unistd.h>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <thread>

namespace mtfn::cli {
namespace {

namespace fs = std::filesystem;
using namespace mtfn::igtlink;
using Clock = std::chrono::steady_clock;

struct BenchNavigateOptions {
  std::string out;
  int settled = 800, restarts = 5, warmThreads = NavigationConfig().warmThreads;
  double moveDeg = 8;
  bool json = false;
};

double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

/// The server restarted `restarts` times on the same port under a client receiving 100 Hz
/// transforms: from the new server listening to the client connected, and to its first new
/// message in the store (s).
std::pair<Tail, Tail> reconnection(int restarts) {
  int port = 0;
  {
    IgtlServer probe(ServerOptions{"127.0.0.1", 0});
    port = probe.port();
  }
  auto store = std::make_shared<DeviceStore>();
  ClientOptions co;
  co.port = port;
  IgtlClient client(co, store);
  std::vector<double> toConnect, toMessage;
  auto serveUntil = [&](IgtlServer& server, const std::function<bool()>& done, double seconds) {
    const auto t0 = Clock::now();
    for (int k = 0; !done() && since(t0) < seconds; ++k) {
      server.broadcast({"TRANSFORM",
                        "NeedleToTracker",
                        timestampFromSeconds(k * 0.01),
                        encodeTransform(makeTranslation(Vec3(k, 0, 0))),
                        {{"TransformStatus", {3, "OK"}}},
                        0});
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  };
  {
    IgtlServer server(ServerOptions{"127.0.0.1", port});
    server.start();
    client.start();
    serveUntil(
        server, [&] { return store->latest("NeedleToTracker").has_value(); }, 10);
    server.stop();
  }
  for (int r = 0; r < restarts; ++r) {
    std::this_thread::sleep_for(std::chrono::milliseconds(300)); // the server is down meanwhile
    const uint64_t connects = client.stats().connects;
    const uint64_t seen = store->latest("NeedleToTracker") ? store->latest("NeedleToTracker")->sequence : 0;
    IgtlServer server(ServerOptions{"127.0.0.1", port});
    const auto listening = Clock::now();
    server.start();
    double connected = NAN;
    serveUntil(
        server,
        [&] {
          if (std::isnan(connected) && client.stats().connects > connects) connected = since(listening);
          const auto s = store->latest("NeedleToTracker");
          return s && s->sequence > seen;
        },
        10);
    toConnect.push_back(connected);
    toMessage.push_back(since(listening));
    server.stop();
  }
  client.stop();
  return {tailOf(toConnect), tailOf(toMessage)};
}

void run(const BenchNavigateOptions& o) {
  const fs::path out = o.out.empty() ? fs::temp_directory_path() / ("mtfn_bench_navigate_" + std::to_string(::getpid()))
                                     : fs::path(o.out);
  fs::create_directories(out);
  const double cpu0 = processCpuMs();

  // The session: the demo's torso, an AP shot at 0 s and one after a C-arm move at 3 s,
  // replayed in a loop (so the C-arm goes back and forth) until `settled` tool updates were
  // navigated on registered shots: every shot after the first is a warm re-registration.
  SessionRequest r;
  r.outDir = (out / "session").string();
  r.framePath = resourcesDir() + "/Frames/MountingFrame19.frame.json";
  r.frame = readFrame(r.framePath);
  r.pyramid = readPyramid(resourcesDir() + "/Phantoms/Pyramid13.pyramid.json");
  r.duration = 6;
  r.shots = {0.0, 3.0};
  r.shotPrimary = {0.0, o.moveDeg};
  r.insertStart = 0.5;
  r.insertEnd = 5.5;
  VolumeF ct;
  {
    ScopedTimer t("torso phantom");
    PhantomGrid g;
    g.size = {183, 140, 399};
    g.spacing = Vec3(1.6, 1.6, 1.0);
    ct = generateTorsoPhantom(g);
    for (float& x : ct.voxels) x = std::nearbyint(x);
    r.ctPath = (out / "torso_ct.nrrd").string();
    writeVolume(ct, r.ctPath, VoxelType::Int16);
  }
  const SessionSummary ss = simulateSession(r, ct);

  ReplayOptions ro;
  ro.waitForClient = true;
  ro.loop = true;
  BackgroundReplay server(ss.recording, ro);
  LiveNavigationRequest q;
  q.port = server.port();
  q.out = (out / "navigation").string();
  q.duration = 600;
  q.stopAfterSettled = o.settled;
  q.overlayEvery = 1e9; // one overlay: the PNGs are not what is measured
  NavigationConfig& c = q.config;
  c.carm = readCArm(ss.carm);
  c.frame = r.frame;
  c.trackerToFG = ss.calibrationFit.trackerToFG;
  c.initialPatientToFG = readInitPose(ss.init);
  c.target = ss.target;
  c.monitorGamma = ss.monitorGamma;
  c.warmThreads = o.warmThreads;
  q.truth = readSessionTruth(ss.truth);
  q.ct = std::shared_ptr<const VolumeF>(&ct, [](const VolumeF*) {});
  const auto t0 = Clock::now();
  const LiveNavigationSummary s = navigateLive(q);
  const double wall = since(t0);
  server.stop();
  std::vector<double> warmReady, warmRegistration, coldReady, warmCpu, warmProcessCpu, warmEvaluations;
  for (const ShotReport& sh : s.shots) {
    if (!sh.registered) continue;
    (sh.warmStart ? warmReady : coldReady).push_back(sh.shotToReadySeconds);
    if (sh.warmStart) warmRegistration.push_back(sh.seconds);
    if (sh.warmStart) warmCpu.push_back(sh.cpuSeconds);
    if (sh.warmStart) warmProcessCpu.push_back(sh.processCpuSeconds);
    if (sh.warmStart) warmEvaluations.push_back(double(sh.evaluations));
  }
  const Tail wr = tailOf(warmReady), wreg = tailOf(warmRegistration), cr = tailOf(coldReady), wcpu = tailOf(warmCpu),
             wpcpu = tailOf(warmProcessCpu), wev = tailOf(warmEvaluations);
  const auto [connect, message] = reconnection(o.restarts);
  const double cpu = processCpuMs() - cpu0;

  auto j = [](const Tail& t) {
    auto num = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(); };
    return nlohmann::json{{"p50", num(t.p50)}, {"p99", num(t.p99)}, {"max", num(t.max)}, {"n", t.n}};
  };
  if (o.json) {
    std::cout << nlohmann::json{{"name", "navigate"},
                                {"latency_ms", j(s.latencyMs)},
                                {"latency_during_registration_ms", j(s.latencyBusyMs)},
                                {"warm_shot_to_ready_s", j(wr)},
                                {"warm_registration_s", j(wreg)},
                                {"warm_worker_cpu_s", j(wcpu)},
                                {"warm_process_cpu_s", j(wpcpu)},
                                {"warm_evaluations", j(wev)},
                                {"warm_threads", resolvedWarmThreads(o.warmThreads)},
                                {"cold_shot_to_ready_s", j(cr)},
                                {"reconnect_connected_s", j(connect)},
                                {"reconnect_first_message_s", j(message)},
                                {"tip_error_3d_mm", j(s.tipError3dMm)},
                                {"tip_error_2d_px", j(s.tipError2dPx)},
                                {"tip_error_2d_mm_mean", s.tipError2dMm.mean},
                                {"tip_error_2d_pose_share_mm_mean", s.tipError2dPoseMm.mean},
                                {"tip_error_2d_calibration_share_mm_mean", s.tipError2dCalibrationMm.mean},
                                {"roadmap_needles_pose_share_mm_mean", s.roadmapGridPoseMm.mean},
                                {"move_deg", o.moveDeg},
                                {"shots", s.shots.size()},
                                {"settled_updates", s.settledUpdates},
                                {"wall_s", wall},
                                {"cpu_ms", cpu},
                                {"out", out.string()}}
                     .dump()
              << std::endl;
    return;
  }
  std::printf(
      "navigation over loopback: a %.0f s session looped, AP / LAO %.0f shots (patient still), %zu shots "
      "processed, %d updates on registered shots, %.1f s wall; %s\n",
      r.duration, o.moveDeg, s.shots.size(), s.settledUpdates, wall, out.string().c_str());
  std::printf(
      "  latency read complete -> Eq. 1 + Eq. 2 updated: idle p50 %.3f p99 %.3f max %.3f ms (%zu); during a "
      "registration p50 %.3f p99 %.3f max %.3f ms (%zu)  [goal p99 <= 5 ms]\n",
      s.latencyMs.p50, s.latencyMs.p99, s.latencyMs.max, s.latencyMs.n, s.latencyBusyMs.p50, s.latencyBusyMs.p99,
      s.latencyBusyMs.max, s.latencyBusyMs.n);
  std::printf(
      "  warm re-registration after a %.0f deg C-arm move: shot on the monitor -> in use p50 %.3f max %.3f s, "
      "the registration alone p50 %.3f max %.3f s (%.0f evaluations p50, %d threads), the worker thread's CPU time "
      "(pose + registration) p50 %.3f max %.3f s, the process's meanwhile p50 %.3f max %.3f s (%zu)  [goal <= 0.3 s]; "
      "cold first shot %.2f s\n",
      o.moveDeg, wr.p50, wr.max, wreg.p50, wreg.max, wev.p50, resolvedWarmThreads(o.warmThreads), wcpu.p50, wcpu.max,
      wpcpu.p50, wpcpu.max, wr.n, cr.p50);
  std::printf(
      "  reconnection after a server restart: listening -> connected p50 %.3f max %.3f s, -> first message "
      "p50 %.3f max %.3f s (%zu restarts)  [goal <= 1 s]\n",
      connect.p50, connect.max, message.p50, message.max, message.n);
  std::printf(
      "  tip error against the truth: 3D p50 %.3f max %.3f mm; 2D p50 %.2f max %.2f px, mean %.3f mm at the detector "
      "(the pose's share %.3f mm, the calibration's %.3f mm; the pose on the roadmap experiment's needles %.3f mm)\n",
      s.tipError3dMm.p50, s.tipError3dMm.max, s.tipError2dPx.p50, s.tipError2dPx.max, s.tipError2dMm.mean,
      s.tipError2dPoseMm.mean, s.tipError2dCalibrationMm.mean, s.roadmapGridPoseMm.mean);
  std::printf("  CPU %.0f ms in all\n", cpu);
}

void addBenchNavigate(CLI::App& bench) {
  auto o = std::make_shared<BenchNavigateOptions>();
  auto* sub = bench.add_subcommand(
      "navigate",
      "Live navigation over loopback on a simulated session: latency read -> Eq. 1/Eq. 2 updated (idle and during a "
      "registration), warm re-registration after a C-arm move, reconnection after a server restart");
  sub->add_option("--out", o->out, "Working folder (default: a temporary one)");
  sub->add_option("--settled", o->settled, "Stop after this many tool updates on registered shots")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  sub->add_option("--move", o->moveDeg, "C-arm move between shots, deg")->capture_default_str();
  sub->add_option("--warm-threads", o->warmThreads,
                  "Threads of a warm re-registration, 1 or 2 (0: 2 with at least 3 cores, else 1)")
      ->capture_default_str()
      ->check(CLI::Range(0, 2));
  sub->add_flag("--json", o->json, "One JSON line on stdout; logs on stderr");
  sub->callback([o] { run(*o); });
}

const SubcommandRegistration reg{"bench", "navigate", &addBenchNavigate};
} // namespace
} // namespace mtfn::cli
