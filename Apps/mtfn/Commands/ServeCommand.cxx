// mtfn serve: a PlusServer-compatible OpenIGTLink server that replays a Plus sequence file
// at its recorded rate (Docs/OpenIGTLink.md).
#include "CommandSupport.h"

#include "Core/Error.h"
#include "OpenIGTLink/SequenceReplay.h"

#include <nlohmann/json.hpp>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <thread>

namespace mtfn::cli {
namespace {

using namespace mtfn::igtlink;

std::atomic<bool> g_stop{false};
extern "C" void onSignal(int) { g_stop = true; }

struct ServeOptions {
  std::string recording, address = "127.0.0.1";
  int port = 18944;
  bool loop = false, waitForClient = false, wallClock = false, json = false;
  double speed = 1, duration = 0;
};

std::string fixed(double x, int digits) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", digits, x);
  return b;
}

void run(const ServeOptions& o) {
  ReplayOptions ro;
  ro.loop = o.loop;
  ro.speed = o.speed;
  ro.waitForClient = o.waitForClient;
  ro.recordedTimestamps = !o.wallClock;
  SequenceReplay replay(o.recording, ro);
  ServerOptions so;
  so.address = o.address;
  so.port = o.port;
  IgtlServer server(so);
  std::string names;
  for (const auto& [name, track] : replay.sequence().transforms) names += (names.empty() ? "" : ", ") + name;
  const auto& im = replay.images();
  log("serving " + o.recording + ": " + std::to_string(replay.sequence().frameCount) + " frames over " +
      fixed(replay.duration(), 2) + " s; images: " +
      (im.hasImages() ? std::to_string(im.width) + "x" + std::to_string(im.height) + " as Image_Reference" : "none") +
      "; transforms: " + (names.empty() ? "none" : names));
  log("listening on " + o.address + ":" + std::to_string(server.port()) + (o.loop ? " (looping; Ctrl-C stops)" : ""));
  g_stop = false;
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  server.start();
  std::thread timer;
  if (o.duration > 0)
    timer = std::thread([&] {
      const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(o.duration);
      while (!g_stop && std::chrono::steady_clock::now() < end)
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      g_stop = true;
    });
  if (o.waitForClient) log("waiting for a client");
  const ReplayStats rs = replay.run(server, g_stop);
  // Let queued messages leave before closing the connections.
  for (int i = 0; i < 100; ++i) {
    bool empty = true;
    for (const auto& c : server.stats().clients) empty = empty && c.queuedBytes == 0;
    if (empty) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  g_stop = true;
  if (timer.joinable()) timer.join();
  const ServerStats ss = server.stats();
  server.stop();
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  if (o.json) {
    nlohmann::json j{{"recording", o.recording},
                     {"address", o.address},
                     {"port", server.port()},
                     {"frames", rs.frames},
                     {"images", rs.images},
                     {"transforms", rs.transforms},
                     {"invalid_transforms", rs.invalidTransforms},
                     {"loops", rs.loops},
                     {"seconds", rs.seconds},
                     {"clients_accepted", ss.accepted},
                     {"dropped_messages", ss.dropped}};
    std::cout << j.dump() << std::endl;
  } else {
    std::cout << "sent " << rs.frames << " frames (" << rs.images << " images, " << rs.transforms << " transforms, "
              << rs.invalidTransforms << " with a status other than OK, to version-2 clients only) in "
              << fixed(rs.seconds, 2) << " s, " << rs.loops << " pass" << (rs.loops == 1 ? "" : "es") << "; "
              << ss.accepted << " clients, " << ss.dropped << " messages dropped for slow clients\n";
  }
}

void addServeCommand(CLI::App& app) {
  auto o = std::make_shared<ServeOptions>();
  auto* cmd = app.add_subcommand(
      "serve",
      "Replay a Plus sequence file as PlusServer would stream it: the image as Image_Reference, each XToY transform under its "
      "name with Plus's TransformStatus (header-version-2 metadata; version-1 clients get the valid transforms only), TDATA "
      "after STT_TDATA, at the recorded rate, to several clients.");
  cmd->add_option("RECORDING", o->recording, "Plus sequence file (.igs.mha, .seq.mha; raw or zlib-compressed)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--port", o->port, "TCP port (0: any free port, printed)")
      ->capture_default_str()
      ->check(CLI::Range(0, 65535));
  cmd->add_option("--address", o->address, "Address to listen on (0.0.0.0: every interface)")->capture_default_str();
  cmd->add_flag("--loop", o->loop, "Start again after the last frame, until stopped");
  cmd->add_option("--speed", o->speed, "Playback rate relative to the recording")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--duration", o->duration, "Stop after this many seconds (0: at the end of the recording)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--wait-for-client", o->waitForClient, "Start the recording's clock when the first client connects");
  cmd->add_flag("--wall-clock-timestamps", o->wallClock,
                "Stamp messages with the local UTC clock instead of the recording's timestamps");
  cmd->add_flag("--json", o->json, "Print the summary as one JSON line on stdout");
  cmd->callback([o] { run(*o); });
}

const CommandRegistration reg{"serve", &addServeCommand};
} // namespace
} // namespace mtfn::cli
