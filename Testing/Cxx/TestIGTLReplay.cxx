// Plus sequence images and the replay server: frames read raw and zlib-compressed against
// ITK's MetaImage reader and hand-written files; a replay read back by our client in
// versions 1 and 2 (images bit for bit, recorded timestamps, Plus's tool status).
#include "TestIGTLSupport.h"
#include "TestSupport.h"

#include "Core/Error.h"
#include "IO/PlusSequenceImages.h"
#include "IO/VolumeIO.h"
#include "OpenIGTLink/IgtlClient.h"
#include "OpenIGTLink/LoopbackLink.h"
#include "OpenIGTLink/SequenceReplay.h"

#include <gtest/gtest.h>
#include <zlib.h>

#include <fstream>
#include <mutex>
#include <thread>

using namespace mtfn;
using namespace mtfn::igtlink;

namespace {

/// A Plus-style header with two tracked frames and W x H x 2 pixels (raw or zlib).
std::string writeSequence(const test::TempDir& dir, const std::string& name, int w, int h, int channels,
                          const std::string& type, const std::vector<uint8_t>& pixels, bool compress) {
  std::vector<uint8_t> data = pixels;
  if (compress) {
    uLongf n = compressBound(pixels.size());
    data.resize(n);
    EXPECT_EQ(compress2(data.data(), &n, pixels.data(), pixels.size(), 6), Z_OK);
    data.resize(n);
  }
  const std::string path = dir.file(name);
  std::ofstream out(path, std::ios::binary);
  out << "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
      << "CompressedData = " << (compress ? "True" : "False") << "\n"
      << (compress ? "CompressedDataSize = " + std::to_string(data.size()) + "\n" : "")
      << "ElementSpacing = 0.5 0.25 1\n"
      << "DimSize = " << w << " " << h << " 2\nElementNumberOfChannels = " << channels << "\nElementType = " << type
      << "\n"
      << "Seq_Frame0000_NeedleToTrackerTransform = 1 0 0 1 0 1 0 2 0 0 1 3 0 0 0 1\n"
      << "Seq_Frame0000_NeedleToTrackerTransformStatus = OK\nSeq_Frame0000_Timestamp = 10\n"
      << "Seq_Frame0001_NeedleToTrackerTransform = 1 0 0 4 0 1 0 5 0 0 1 6 0 0 0 1\n"
      << "Seq_Frame0001_NeedleToTrackerTransformStatus = MISSING\nSeq_Frame0001_Timestamp = 10.1\n"
      << "Seq_Frame0001_ImageStatus = INVALID\n"
      << "ElementDataFile = LOCAL\n";
  out.write(reinterpret_cast<const char*>(data.data()), std::streamsize(data.size()));
  return path;
}

uint64_t messagesOf(const DeviceStore& store, const std::string& device, const std::string& type) {
  for (const auto& r : store.report())
    if (r.deviceName == device && r.type == type) return r.counters.messages;
  return 0;
}

} // namespace

TEST(IGTLReplay, CompressedPlusFramesMatchItksMetaImageReader) {
  MTFN_REQUIRE_SHARED(path, "plus/SyntheticVideoBuffer20.igs.mha");
  PlusImageReader reader(path);
  const PlusImageLayout& L = reader.layout();
  ASSERT_EQ(L.width, 320);
  ASSERT_EQ(L.height, 240);
  ASSERT_EQ(L.frames, 20);
  EXPECT_TRUE(L.compressed);
  EXPECT_NEAR(L.spacing[0], 0.3, 1e-12);
  EXPECT_EQ(L.orientation, "MFA");
  const VolumeF itk = readVolume(path); // ITK's MetaIO inflates the same data independently
  ASSERT_EQ(itk.size[0], 320);
  ASSERT_EQ(itk.size[2], 20);
  cv::Mat frame;
  int frames = 0;
  double maxDiff = 0;
  while (reader.next(frame)) {
    ASSERT_EQ(frame.type(), CV_8UC1);
    for (int r = 0; r < 240; ++r)
      for (int c = 0; c < 320; ++c)
        maxDiff = std::max(maxDiff, std::abs(frame.at<uint8_t>(r, c) - double(itk.at(c, r, frames))));
    ++frames;
  }
  EXPECT_EQ(frames, 20);
  EXPECT_EQ(maxDiff, 0.0);
  reader.rewind();
  ASSERT_TRUE(reader.next(frame));
  EXPECT_EQ(frame.at<uint8_t>(120, 160), uint8_t(itk.at(160, 120, 0)));
}

TEST(IGTLReplay, HandWrittenRawAndZlibFramesRgbAnd16Bit) {
  test::TempDir dir;
  std::vector<uint8_t> rgb(4 * 3 * 3 * 2);
  for (size_t i = 0; i < rgb.size(); ++i) rgb[i] = uint8_t(7 * i + 1);
  for (bool z : {false, true}) {
    PlusImageReader r(writeSequence(dir, z ? "rgb_z.igs.mha" : "rgb.igs.mha", 4, 3, 3, "MET_UCHAR", rgb, z));
    EXPECT_FALSE(r.layout().frameValid[1]);
    cv::Mat f;
    ASSERT_TRUE(r.next(f));
    ASSERT_TRUE(r.next(f));
    EXPECT_FALSE(r.next(f));
    EXPECT_EQ(f.type(), CV_8UC3);
    EXPECT_EQ(f.at<cv::Vec3b>(2, 1)[2], rgb[36 + (2 * 4 + 1) * 3 + 2]);
  }
  std::vector<uint8_t> u16(5 * 2 * 2 * 2);
  for (size_t i = 0; i < u16.size(); i += 2) {
    u16[i] = uint8_t(i); // little-endian 16-bit: low byte first
    u16[i + 1] = uint8_t(0x80);
  }
  PlusImageReader r16(writeSequence(dir, "u16.igs.mha", 5, 2, 1, "MET_USHORT", u16, true));
  cv::Mat f;
  ASSERT_TRUE(r16.next(f));
  EXPECT_EQ(f.type(), CV_16UC1);
  EXPECT_EQ(f.at<uint16_t>(1, 2), 0x8000 + 14);
  // Too little raw data, and zlib data cut short.
  auto shortRaw = rgb;
  shortRaw.resize(rgb.size() - 5);
  const std::string cut = writeSequence(dir, "short.igs.mha", 4, 3, 3, "MET_UCHAR", shortRaw, false);
  test::expectInputError([&] { PlusImageReader bad(cut); }, cut, "pixel data holds");
  std::vector<uint8_t> big(64 * 64 * 2);
  for (auto& b : big) b = uint8_t(std::rand());
  const std::string zpath = writeSequence(dir, "z.igs.mha", 64, 64, 1, "MET_UCHAR", big, true);
  {
    std::string bytes = test::readFileBytes(zpath);
    bytes.resize(bytes.size() - 1000);
    std::ofstream(zpath, std::ios::binary) << bytes;
  }
  PlusImageReader zr(zpath);
  test::expectInputError(
      [&] {
        while (zr.next(f)) {}
      },
      zpath, "ends early");
}

TEST(IGTLReplay, ReplayOfARecordingReadBackByVersion1AndVersion2Clients) {
  test::TempDir dir;
  std::vector<uint8_t> px(16 * 8 * 2);
  for (size_t i = 0; i < px.size(); ++i) px[i] = uint8_t(i * 13);
  const std::string path = writeSequence(dir, "session.igs.mha", 16, 8, 1, "MET_UCHAR", px, true);
  ReplayOptions ro;
  ro.waitForClient = true;
  SequenceReplay replay(path, ro);
  ServerOptions so;
  so.port = 0;
  IgtlServer server(so);
  server.start();
  auto s1 = std::make_shared<DeviceStore>(), s2 = std::make_shared<DeviceStore>();
  ClientOptions c1o, c2o;
  c1o.port = c2o.port = server.port();
  c1o.requestVersion2 = false;
  IgtlClient c1(c1o, s1), c2(c2o, s2);
  std::mutex m;
  std::vector<std::shared_ptr<const DeviceSample>> all2;
  c2.setObserver([&](const std::shared_ptr<const DeviceSample>& s) {
    std::lock_guard<std::mutex> lock(m);
    all2.push_back(s);
  });
  c1.start();
  c2.start();
  ASSERT_TRUE(test::waitUntil(
      [&] {
        const auto st = server.stats();
        return st.clients.size() == 2 && (st.clients[0].headerVersion == 2 || st.clients[1].headerVersion == 2);
      },
      10));
  std::atomic<bool> stop{false};
  const ReplayStats rs = replay.run(server, stop);
  EXPECT_EQ(rs.frames, 2u);
  EXPECT_EQ(rs.images, 1u); // frame 1's image is INVALID
  EXPECT_EQ(rs.transforms, 2u);
  EXPECT_EQ(rs.invalidTransforms, 1u);
  EXPECT_GE(rs.seconds, 0.1 - 0.02); // the recorded 0.1 s between the frames
  ASSERT_TRUE(test::waitUntil([&] { return messagesOf(*s2, "NeedleToTracker", "TRANSFORM") == 2; }, 10));
  ASSERT_TRUE(test::waitUntil([&] { return messagesOf(*s1, "Image_Reference", "IMAGE") == 1; }, 10));
  c1.stop();
  c2.stop();
  // Version 1: only the valid transform, no status. Version 2: both, with Plus's status.
  EXPECT_EQ(messagesOf(*s1, "NeedleToTracker", "TRANSFORM"), 1u);
  EXPECT_EQ(s1->latest("NeedleToTracker")->toolStatus, "");
  const auto last = s2->latest("NeedleToTracker", "TRANSFORM");
  EXPECT_EQ(last->toolStatus, "MISSING");
  EXPECT_NEAR(last->senderTime, 10.1, 1e-6);
  EXPECT_NEAR((*last->transform)(1, 3), 5.0, 1e-6);
  const auto image = s1->latest("Image_Reference", "IMAGE");
  ASSERT_TRUE(image && image->image);
  EXPECT_NEAR(image->senderTime, 10.0, 1e-6);
  EXPECT_EQ(std::vector<uint8_t>(image->image->pixels.data, image->image->pixels.data + 128),
            std::vector<uint8_t>(px.begin(), px.begin() + 128));
  EXPECT_NEAR(image->image->spacing[0], 0.5, 1e-6);
  EXPECT_NEAR(image->image->spacing[1], 0.25, 1e-6);
  // The image reached the version-2 client before the frame's transform.
  std::lock_guard<std::mutex> lock(m);
  ASSERT_GE(all2.size(), 3u);
  EXPECT_EQ(all2[1]->type, "IMAGE"); // all2[0]: the STATUS answer to GET_STATUS
  EXPECT_EQ(all2[2]->type, "TRANSFORM");
  server.stop();
}

TEST(IGTLReplay, RealTrackerRecordingStatusCountsSurviveTheReplay) {
  MTFN_REQUIRE_SHARED(path, "plus/EightLandmarkPointsTracked.igs.mha");
  ReplayOptions ro;
  ro.speed = 100; // about 66 s recorded: 0.7 s here
  ro.waitForClient = true;
  SequenceReplay replay(path, ro);
  EXPECT_FALSE(replay.images().hasImages());
  LoopbackLink link;
  IgtlServer& server = link.server;
  IgtlClient& client = link.client;
  const std::shared_ptr<DeviceStore>& s2 = link.store;
  client.start();
  ASSERT_TRUE(
      test::waitUntil([&] { return server.clientCount() == 1 && server.stats().clients[0].headerVersion == 2; }, 10));
  std::atomic<bool> stop{false};
  const ReplayStats rs = replay.run(server, stop);
  uint64_t expected = 0;
  for (const auto& [name, track] : replay.sequence().transforms)
    for (const auto& s : track.status) expected += s != "ABSENT";
  EXPECT_EQ(rs.transforms, expected);
  for (const auto& [name, track] : replay.sequence().transforms) {
    size_t present = 0;
    for (const auto& s : track.status) present += s != "ABSENT";
    const std::string& device = name; // a structured binding cannot be captured before C++20 (clang)
    EXPECT_TRUE(test::waitUntil([&] { return messagesOf(*s2, device, "TRANSFORM") == present; }, 10))
        << name << ": " << messagesOf(*s2, name, "TRANSFORM") << " of " << present;
    const auto latest = s2->latest(name, "TRANSFORM");
    ASSERT_TRUE(latest);
    EXPECT_EQ(latest->toolStatus, track.status.back());
    EXPECT_NEAR(latest->senderTime, replay.sequence().timestamps.back(), 1e-6);
    EXPECT_LT((*latest->transform - track.matrices.back()).cwiseAbs().maxCoeff(), 1e-3);
  }
  const auto st = client.stats();
  EXPECT_EQ(st.badCrc + st.malformed + st.outOfSync, 0u);
  client.stop();
  server.stop();
}

TEST(IGTLReplay, WrittenImageSequenceReadsBackWithItkOurReaderAndTheTrackerReader) {
  test::TempDir dir;
  PlusSequence seq;
  seq.frameCount = 5;
  for (int f = 0; f < 5; ++f) seq.timestamps.push_back(3 + 0.25 * f);
  auto& t = seq.transforms["StylusToTracker"];
  for (int f = 0; f < 5; ++f) {
    t.matrices.push_back(makeTranslation(Vec3(f, 2 * f, 3)));
    t.status.push_back(f == 2 ? "MISSING" : "OK");
  }
  std::vector<cv::Mat> frames;
  for (int f = 0; f < 5; ++f) {
    cv::Mat m(7, 9, CV_16UC1);
    for (int i = 0; i < 63; ++i) m.at<uint16_t>(i / 9, i % 9) = uint16_t(1000 * f + 13 * i);
    frames.push_back(m);
  }
  for (bool compress : {true, false}) {
    const std::string path = dir.file(compress ? "z.igs.mha" : "raw.igs.mha");
    writePlusSequenceWithImages(
        seq, 9, 7, CV_16UC1, Vec3(0.4, 0.5, 1), [&](int f) { return f == 3 ? cv::Mat() : frames[f]; }, path, compress);
    const VolumeF itk = readVolume(path); // ITK's MetaImage reader, independently
    ASSERT_EQ(itk.size[0], 9);
    ASSERT_EQ(itk.size[1], 7);
    ASSERT_EQ(itk.size[2], 5);
    EXPECT_NEAR(itk.spacing[0], 0.4, 1e-12);
    for (int f = 0; f < 5; ++f)
      for (int i = 0; i < 63; ++i)
        ASSERT_EQ(itk.at(i % 9, i / 9, f), f == 3 ? 0.0f : float(1000 * f + 13 * i)) << "frame " << f << " pixel " << i;
    PlusImageReader reader(path);
    EXPECT_FALSE(reader.layout().frameValid[3]);
    EXPECT_TRUE(reader.layout().frameValid[4]);
    cv::Mat got;
    for (int f = 0; reader.next(got); ++f) {
      if (f != 3) { EXPECT_EQ(cv::norm(got, frames[f], cv::NORM_INF), 0.0); }
    }
    const PlusSequence back = readPlusSequence(path);
    EXPECT_EQ(back.frameCount, 5);
    EXPECT_EQ(back.transforms.at("StylusToTracker").status[2], "MISSING");
    EXPECT_DOUBLE_EQ(back.timestamps[4], 4.0);
    EXPECT_DOUBLE_EQ(back.transforms.at("StylusToTracker").matrices[4](1, 3), 8.0);
  }
}

TEST(IGTLReplay, LoopingShiftsTimestampsByWholeRecordingLengths) {
  test::TempDir dir;
  std::vector<uint8_t> px(16 * 8 * 2, 9);
  const std::string path = writeSequence(dir, "loop.igs.mha", 16, 8, 1, "MET_UCHAR", px, false);
  ReplayOptions ro;
  ro.loop = true;
  ro.speed = 4;
  ro.waitForClient = true;
  SequenceReplay replay(path, ro);
  LoopbackLink link;
  IgtlServer& server = link.server;
  IgtlClient& client = link.client;
  std::mutex m;
  std::vector<double> times;
  client.setObserver([&](const std::shared_ptr<const DeviceSample>& s) {
    std::lock_guard<std::mutex> lock(m);
    if (s->type == "TRANSFORM") times.push_back(s->senderTime);
  });
  client.start();
  std::atomic<bool> stop{false};
  std::thread player([&] { replay.run(server, stop); });
  const bool enough = test::waitUntil(
      [&] {
        std::lock_guard<std::mutex> lock(m);
        return times.size() >= 3; // frame 0 of each pass (frame 1 is MISSING: version 2 gets it too)
      },
      20);
  stop = true;
  player.join();
  client.stop();
  server.stop();
  ASSERT_TRUE(enough);
  std::lock_guard<std::mutex> lock(m);
  // Recording: 10.0 and 10.1 s; one pass = 0.1 s + one frame interval (0.1 s).
  EXPECT_NEAR(times[0], 10.0, 1e-6);
  EXPECT_NEAR(times[1], 10.1, 1e-6);
  EXPECT_NEAR(times[2], 10.2, 1e-6);
  for (size_t i = 1; i < times.size(); ++i) EXPECT_GT(times[i], times[i - 1]);
}
