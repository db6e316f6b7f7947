// A bounded loopback load: 30 fps 1024 x 1024 frames plus 40 Hz transforms for a few
// seconds through our server and client; every message must arrive, in order, intact
// (each frame's pixels are a known pattern, each transform a known pose). The 2-minute run
// with latency and memory figures is `mtfn bench igtl` (Docs/OpenIGTLink.md).
#include "TestIGTLSupport.h"
#include "TestSupport.h"

#include "OpenIGTLink/IgtlClient.h"
#include "OpenIGTLink/IgtlServer.h"
#include "OpenIGTLink/LoopbackLink.h"
#include "OpenIGTLink/MessageContent.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <thread>

using namespace mtfn;
using namespace mtfn::igtlink;

namespace {

double rssMb() {
  std::ifstream in("/proc/self/statm");
  long pages = 0, resident = 0;
  in >> pages >> resident;
  return resident * 4096.0 / (1 << 20);
}

Mat4 poseNumber(int k) { return makeRigid(rotationFromEulerXYZ(Vec3(0.001 * k, 0.2, -0.1)), Vec3(k, -k, 0.5 * k)); }

} // namespace

TEST(IGTLLoad, ThreeSecondsOf30FpsMegapixelFramesAnd40HzTransformsArriveComplete) {
  const double seconds = 3;
  const int W = 1024, H = 1024;
  LoopbackLink link;
  IgtlServer& server = link.server;
  IgtlClient& client = link.client;
  cv::Mat base(H, W, CV_8UC1);
  for (int r = 0; r < H; ++r)
    for (int c = 0; c < W; ++c) base.at<uint8_t>(r, c) = uint8_t(r * 7 + c * 3);
  std::atomic<int> images{0}, badImages{0}, transforms{0}, badTransforms{0};
  int nextImage = 0, nextPose = 0; // touched by the receiving thread only
  client.setObserver([&](const std::shared_ptr<const DeviceSample>& s) {
    if (s->type == "IMAGE") {
      const int f = std::stoi(s->metadata.at("Frame").value);
      bool ok = f == nextImage++ && s->image->pixels.size() == base.size();
      for (int r = 0; ok && r < H; ++r) {
        const uint8_t* got = s->image->pixels.ptr<uint8_t>(r);
        const uint8_t* want = base.ptr<uint8_t>(r);
        for (int c = 0; c < W; ++c) ok = ok && got[c] == uint8_t(want[c] + f);
      }
      ++images;
      if (!ok) ++badImages;
    } else if (s->type == "TRANSFORM") {
      const int k = nextPose++;
      ++transforms;
      if ((*s->transform - poseNumber(k)).cwiseAbs().maxCoeff() > 1e-3 || s->toolStatus != "OK") ++badTransforms;
    }
  });
  client.start();
  ASSERT_TRUE(test::waitUntil(
      [&] { return server.stats().clients.size() == 1 && server.stats().clients[0].headerVersion == 2; }, 10));
  const double rss0 = rssMb();
  const auto start = std::chrono::steady_clock::now();
  int sentImages = 0, sentPoses = 0;
  cv::Mat frame(H, W, CV_8UC1);
  for (;;) {
    const double tImage = sentImages / 30.0, tPose = sentPoses / 40.0;
    const double t = std::min(tImage, tPose);
    if (t >= seconds) break;
    std::this_thread::sleep_until(
        start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(t)));
    if (tImage <= tPose) {
      // base + frame number, wrapping modulo 256 (cv::add would saturate)
      for (int r = 0; r < H; ++r) {
        const uint8_t* b = base.ptr<uint8_t>(r);
        uint8_t* o = frame.ptr<uint8_t>(r);
        for (int c = 0; c < W; ++c) o[c] = uint8_t(b[c] + sentImages);
      }
      ImageContent im;
      im.pixels = frame;
      server.broadcast({"IMAGE",
                        "Image_Reference",
                        timestampFromSeconds(1000 + tImage),
                        encodeImage(im),
                        {{"Frame", {3, std::to_string(sentImages)}}},
                        0});
      ++sentImages;
    } else {
      server.broadcast({"TRANSFORM",
                        "NeedleToTracker",
                        timestampFromSeconds(1000 + tPose),
                        encodeTransform(poseNumber(sentPoses)),
                        {{"TransformStatus", {3, "OK"}}},
                        0});
      ++sentPoses;
    }
  }
  ASSERT_TRUE(test::waitUntil([&] { return images == sentImages && transforms == sentPoses; }, 60))
      << images << " of " << sentImages << " images, " << transforms << " of " << sentPoses << " transforms";
  const double rss1 = rssMb();
  const ClientStats cs = client.stats();
  const ServerStats ss = server.stats();
  client.stop();
  server.stop();
  EXPECT_EQ(badImages, 0);
  EXPECT_EQ(badTransforms, 0);
  EXPECT_EQ(cs.badCrc + cs.malformed + cs.outOfSync + cs.oversized + cs.truncated, 0u);
  EXPECT_EQ(cs.connects, 1u);
  EXPECT_EQ(ss.dropped, 0u);
  std::printf("[ figure ] %d frames of %dx%d and %d transforms in %.1f s; RSS %.0f -> %.0f MB\n", sentImages, W, H,
              sentPoses, seconds, rss0, rss1);
  // Latest-value store and bounded queues: memory does not follow the amount streamed
  // (about 270 MB here); a generous bound, not a measurement. AddressSanitizer keeps freed
  // memory in its quarantine (256 MB by default) before reusing it: its share is added.
  EXPECT_LT(rss1 - rss0, 100.0 + (test::kAddressSanitizer ? 256.0 : 0.0));
}
