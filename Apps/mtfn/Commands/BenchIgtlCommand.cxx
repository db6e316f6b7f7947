// mtfn bench igtl: loopback OpenIGTLink load through our server and client (30 fps
// megapixel frames + 40 Hz transforms by default, 2 minutes): lost and corrupted messages,
// memory over time, and the latency from a message's last byte read to its value in the
// store (what a navigation loop polling the store waits for), optionally with busy threads
// standing in for a registration (Docs/OpenIGTLink.md).
#include "BenchSupport.h"
#include "CommandSupport.h"

#include "Core/Error.h"
#include "OpenIGTLink/IgtlClient.h"
#include "OpenIGTLink/IgtlServer.h"
#include "OpenIGTLink/LoopbackLink.h"
#include "OpenIGTLink/MessageContent.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <mutex>
#include <thread>

namespace mtfn::cli {
namespace {

using namespace mtfn::igtlink;
using Clock = std::chrono::steady_clock;

struct BenchIgtlOptions {
  double seconds = 120, fps = 30, hz = 40;
  int size = 1024, busyThreads = 0;
  bool json = false;
};

double rssMb() {
  std::ifstream in("/proc/self/statm");
  long pages = 0, resident = 0;
  in >> pages >> resident;
  return resident * 4096.0 / (1 << 20);
}

struct Tail {
  double p50 = 0, p99 = 0, max = 0;
  size_t n = 0;
};
Tail tail(std::vector<double> v) {
  Tail t;
  t.n = v.size();
  if (v.empty()) return t;
  std::sort(v.begin(), v.end());
  auto rank = [&](double q) { return v[std::min(v.size() - 1, size_t(std::ceil(q * v.size())) - (q > 0 ? 1 : 0))]; };
  t.p50 = rank(0.5);
  t.p99 = rank(0.99);
  t.max = v.back();
  return t;
}

Mat4 poseNumber(int k) {
  return makeRigid(rotationFromEulerXYZ(Vec3(0.001 * k, 0.2, -0.1)), Vec3(k % 1000, -k % 1000, 0.5));
}

void run(const BenchIgtlOptions& o) {
  if (o.size < 16 || o.size > 4096) throw InputError("--size must be 16..4096");
  LoopbackLink link;
  IgtlServer& server = link.server;
  IgtlClient& client = link.client;
  const int W = o.size, H = o.size;
  cv::Mat base(H, W, CV_8UC1);
  for (int r = 0; r < H; ++r)
    for (int c = 0; c < W; ++c) base.at<uint8_t>(r, c) = uint8_t(r * 7 + c * 3);

  std::mutex m;
  std::vector<double> readToStoreT, readToStoreI, sendToStoreT, sendToStoreI;
  std::atomic<uint64_t> images{0}, transforms{0}, corrupted{0}, outOfOrder{0};
  int nextImage = 0, nextPose = 0;
  client.setObserver([&](const std::shared_ptr<const DeviceSample>& s) {
    if (s->type != "IMAGE" && s->type != "TRANSFORM") return; // e.g. the STATUS answering GET_STATUS
    const double readToStore = std::chrono::duration<double, std::milli>(s->stored - s->received).count();
    const auto sentAt = Clock::time_point(Clock::duration(std::stoll(s->metadata.at("SentAt").value)));
    const double sendToStore = std::chrono::duration<double, std::milli>(s->stored - sentAt).count();
    if (s->type == "IMAGE") {
      const int f = std::stoi(s->metadata.at("Frame").value);
      if (f != nextImage++) ++outOfOrder;
      bool ok = s->image->pixels.rows == H && s->image->pixels.cols == W;
      for (int r = 0; ok && r < H; ++r) {
        const uint8_t* got = s->image->pixels.ptr<uint8_t>(r);
        const uint8_t* want = base.ptr<uint8_t>(r);
        for (int c = 0; c < W; ++c) ok = ok && got[c] == uint8_t(want[c] + f);
      }
      corrupted += ok ? 0 : 1;
      ++images;
      std::lock_guard<std::mutex> lock(m);
      readToStoreI.push_back(readToStore);
      sendToStoreI.push_back(sendToStore);
    } else {
      const int k = nextPose++;
      if ((*s->transform - poseNumber(k)).cwiseAbs().maxCoeff() > 1e-3) ++corrupted;
      ++transforms;
      std::lock_guard<std::mutex> lock(m);
      readToStoreT.push_back(readToStore);
      sendToStoreT.push_back(sendToStore);
    }
  });
  client.start();
  for (int i = 0; i < 500 && !(server.clientCount() == 1 && server.stats().clients[0].headerVersion == 2); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  if (server.clientCount() != 1) throw ProcessingError("the client did not connect to the loopback server");

  std::atomic<bool> busyStop{false};
  std::vector<std::thread> busy;
  for (int i = 0; i < o.busyThreads; ++i)
    busy.emplace_back([&] {
      volatile double x = 1;
      while (!busyStop) x = std::sqrt(x * 1.0000001 + 1e-9);
    });

  log("streaming " + std::to_string(W) + "x" + std::to_string(H) + " frames at " + std::to_string(o.fps) +
      " fps and transforms at " + std::to_string(o.hz) + " Hz for " + std::to_string(o.seconds) + " s over loopback" +
      (o.busyThreads ? " with " + std::to_string(o.busyThreads) + " busy threads" : ""));
  std::vector<double> rss{rssMb()};
  const double cpu0 = processCpuMs();
  const auto start = Clock::now();
  int sentImages = 0, sentPoses = 0;
  double nextRss = 1;
  cv::Mat frame(H, W, CV_8UC1);
  for (;;) {
    const double tImage = sentImages / o.fps, tPose = sentPoses / o.hz, t = std::min(tImage, tPose);
    if (t >= o.seconds) break;
    std::this_thread::sleep_until(start +
                                  std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(t)));
    if (t >= nextRss) {
      rss.push_back(rssMb());
      nextRss += 1;
    }
    const std::string sent = std::to_string(Clock::now().time_since_epoch().count());
    if (tImage <= tPose) {
      for (int r = 0; r < H; ++r) {
        const uint8_t* b = base.ptr<uint8_t>(r);
        uint8_t* q = frame.ptr<uint8_t>(r);
        for (int c = 0; c < W; ++c) q[c] = uint8_t(b[c] + sentImages);
      }
      ImageContent im;
      im.pixels = frame;
      server.broadcast({"IMAGE",
                        "Image_Reference",
                        timestampFromSeconds(1000 + tImage),
                        encodeImage(im),
                        {{"Frame", {3, std::to_string(sentImages)}}, {"SentAt", {3, sent}}},
                        0});
      ++sentImages;
    } else {
      server.broadcast({"TRANSFORM",
                        "NeedleToTracker",
                        timestampFromSeconds(1000 + tPose),
                        encodeTransform(poseNumber(sentPoses)),
                        {{"TransformStatus", {3, "OK"}}, {"SentAt", {3, sent}}},
                        0});
      ++sentPoses;
    }
  }
  const double wall = std::chrono::duration<double>(Clock::now() - start).count();
  for (int i = 0; i < 1000 && (images < uint64_t(sentImages) || transforms < uint64_t(sentPoses)); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  rss.push_back(rssMb());
  const double cpu = processCpuMs() - cpu0;
  busyStop = true;
  for (auto& t : busy) t.join();
  const ClientStats cs = client.stats();
  const ServerStats ss = server.stats();
  client.stop();
  server.stop();

  std::lock_guard<std::mutex> lock(m);
  const Tail rt = tail(readToStoreT), ri = tail(readToStoreI), st = tail(sendToStoreT), si = tail(sendToStoreI);
  const uint64_t lost = (uint64_t(sentImages) - images) + (uint64_t(sentPoses) - transforms);
  const double rssMax = *std::max_element(rss.begin(), rss.end());
  const double rssAfter1s = rss.size() > 2 ? rss[2] : rss.back();
  if (o.json) {
    auto line = [&](const char* name, const Tail& t) {
      nlohmann::json j{{"name", name},
                       {"impl", "mtfn"},
                       {"threads", 2 + o.busyThreads},
                       {"median_ms", t.p50},
                       {"p90_ms", nullptr},
                       {"p99_ms", t.p99},
                       {"max_ms", t.max},
                       {"n", t.n},
                       {"peak_rss_mb", peakRssMb()},
                       {"detector", {W, H}},
                       {"busy_threads", o.busyThreads}};
      std::cout << j.dump() << std::endl;
    };
    line("igtl_read_to_store_transform", rt);
    line("igtl_read_to_store_image", ri);
    line("igtl_send_to_store_transform", st);
    line("igtl_send_to_store_image", si);
    nlohmann::json s{{"name", "igtl_load"},
                     {"impl", "mtfn"},
                     {"seconds", wall},
                     {"frames_sent", sentImages},
                     {"frames_received", uint64_t(images)},
                     {"transforms_sent", sentPoses},
                     {"transforms_received", uint64_t(transforms)},
                     {"lost", lost},
                     {"corrupted", uint64_t(corrupted)},
                     {"out_of_order", uint64_t(outOfOrder)},
                     {"server_dropped", ss.dropped},
                     {"bad_crc", cs.badCrc},
                     {"rss_start_mb", rss.front()},
                     {"rss_after_1s_mb", rssAfter1s},
                     {"rss_max_mb", rssMax},
                     {"rss_end_mb", rss.back()},
                     {"peak_rss_mb", peakRssMb()},
                     {"cpu_ms", cpu},
                     {"busy_threads", o.busyThreads}};
    std::cout << s.dump() << std::endl;
  } else {
    std::printf(
        "OpenIGTLink loopback load, %.1f s: %d frames %dx%d uint8 at %.0f fps + %d transforms at %.0f Hz, header v2%s\n",
        wall, sentImages, W, H, o.fps, sentPoses, o.hz,
        o.busyThreads ? (", " + std::to_string(o.busyThreads) + " busy threads").c_str() : "");
    std::printf(
        "  received   %llu/%d frames, %llu/%d transforms; lost %llu, corrupted %llu, out of order %llu, "
        "dropped by the server %llu, bad CRC %llu\n",
        (unsigned long long)images.load(), sentImages, (unsigned long long)transforms.load(), sentPoses,
        (unsigned long long)lost, (unsigned long long)corrupted.load(), (unsigned long long)outOfOrder.load(),
        (unsigned long long)ss.dropped, (unsigned long long)cs.badCrc);
    std::printf(
        "  read complete -> in store: transforms p50 %.3f p99 %.3f max %.3f ms; images p50 %.3f p99 %.3f max %.3f ms\n",
        rt.p50, rt.p99, rt.max, ri.p50, ri.p99, ri.max);
    std::printf(
        "  broadcast -> in store:     transforms p50 %.3f p99 %.3f max %.3f ms; images p50 %.3f p99 %.3f max %.3f ms\n",
        st.p50, st.p99, st.max, si.p50, si.p99, si.max);
    std::printf("  memory     RSS %.0f MB at the start, %.0f after 1 s, max %.0f, %.0f at the end (peak %.0f)\n",
                rss.front(), rssAfter1s, rssMax, rss.back(), peakRssMb());
    std::printf("  CPU        %.0f ms over %.1f s wall (%.0f%% of one core)\n", cpu, wall, 100 * cpu / (1000 * wall));
  }
}

void addBenchIgtl(CLI::App& bench) {
  auto o = std::make_shared<BenchIgtlOptions>();
  auto* sub = bench.add_subcommand(
      "igtl",
      "Loopback OpenIGTLink load through the engine's server and client: lost/corrupted messages, memory, latency "
      "from a message's last byte read to its value in the store");
  sub->add_option("--seconds", o->seconds, "Duration")->capture_default_str()->check(CLI::PositiveNumber);
  sub->add_option("--fps", o->fps, "Frames per second")->capture_default_str()->check(CLI::PositiveNumber);
  sub->add_option("--hz", o->hz, "Transforms per second")->capture_default_str()->check(CLI::PositiveNumber);
  sub->add_option("--size", o->size, "Frame width = height, pixels (uint8)")->capture_default_str();
  sub->add_option("--busy-threads", o->busyThreads, "Threads spinning meanwhile (a stand-in for a registration)")
      ->capture_default_str()
      ->check(CLI::Range(0, 64));
  sub->add_flag("--json", o->json, "JSON lines on stdout (name, impl, threads, median_ms, ...); logs on stderr");
  sub->callback([o] { run(*o); });
}

const SubcommandRegistration reg{"bench", "igtl", &addBenchIgtl};
} // namespace
} // namespace mtfn::cli
