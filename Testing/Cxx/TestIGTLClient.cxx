// The OpenIGTLink client and its store against peers we did not write: Debian's
// TrackerServer and ImagerServer (openigtlink-examples, version 1), and a scripted peer that
// sends messages written out byte by byte from the specification (TestIGTLSupport.h),
// including version 2 with metadata, an unknown type, a bad CRC, malformed metadata, a
// gigabyte body size, garbage, a message cut short and a server restart.
#include "TestIGTLSupport.h"

#include "OpenIGTLink/IgtlClient.h"
#include "OpenIGTLink/MessageContent.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <thread>

using namespace mtfn;
using namespace mtfn::igtlink;
using mtfn::test::Bytes;

namespace {

ClientOptions loopback(int port) {
  ClientOptions o;
  o.port = port;
  o.initialBackoffMs = 20;
  o.maxBackoffMs = 200;
  return o;
}

uint64_t messagesOf(const DeviceStore& store, const std::string& device, const std::string& type) {
  for (const auto& r : store.report())
    if (r.deviceName == device && r.type == type) return r.counters.messages;
  return 0;
}

DeviceCounters countersOf(const DeviceStore& store, const std::string& device, const std::string& type) {
  for (const auto& r : store.report())
    if (r.deviceName == device && r.type == type) return r.counters;
  return {};
}

} // namespace

TEST(IGTLClient, ReceivesDebianTrackerServerAndReconnectsAfterItsConnectionCloses) {
#ifndef MTFN_IGTL_TrackerServer
  GTEST_SKIP() << "openigtlink-examples sources were not found at configure time";
#else
  const int port = test::freeLoopbackPort();
  test::ChildProcess server({MTFN_IGTL_TrackerServer, std::to_string(port), "50"});
  auto store = std::make_shared<DeviceStore>();
  IgtlClient client(loopback(port), store);
  client.start();
  // TrackerServer sends 100 transforms per connection, then drops the client about 1 s
  // later: the client must come back for the next 100 (generous bound: 30 s).
  const bool more = test::waitUntil([&] { return messagesOf(*store, "Tracker", "TRANSFORM") > 120; }, 30);
  const ClientStats st = client.stats();
  client.stop();
  ASSERT_TRUE(more) << "received " << messagesOf(*store, "Tracker", "TRANSFORM") << " transforms; " << st.lastError;
  EXPECT_GE(st.connects, 2u);
  EXPECT_EQ(st.badCrc, 0u);
  EXPECT_EQ(st.malformed, 0u);
  EXPECT_EQ(st.outOfSync, 0u);
  std::printf("[ figure ] reconnection after TrackerServer dropped us: %.3f s\n", st.lastReconnectSeconds);
  const auto s = store->latest("Tracker", "TRANSFORM");
  ASSERT_TRUE(s && s->transform);
  EXPECT_EQ(s->headerVersion, 1);
  EXPECT_EQ(s->toolStatus, ""); // version 1 carries no status
  // TrackerServer's path: (50 cos phi, 50 sin phi, 50 cos phi).
  const Vec3 t = s->transform->topRightCorner<3, 1>();
  EXPECT_NEAR(t.x(), t.z(), 1e-3);
  EXPECT_NEAR(std::hypot(t.x(), t.y()), 50.0, 1e-3);
  // TrackerServer never sets a timestamp: the header carries whatever libOpenIGTLink 1.11 left
  // in the message object (0 in a plain build; ASan fills fresh allocations with 0xbe, and
  // the client then reads 0xbebebebe s, 3.2e9). The client reports what the wire holds.
  const double asanFill = double(0xbebebebeu) + double(0xbebebebeu) / 4294967296.0; // s . 2^-32 s
  EXPECT_TRUE(s->senderTime == 0.0 || std::abs(s->senderTime - asanFill) < 1e-6) << s->senderTime;
#endif
}

TEST(IGTLClient, ReceivesDebianImagerServerFramesBitForBit) {
#ifndef MTFN_IGTL_ImagerServer
  GTEST_SKIP() << "openigtlink-examples sources were not found at configure time";
#else
  std::vector<std::string> files;
  for (int i = 1; i <= 5; ++i)
    files.push_back(
        test::readFileBytes(std::string(MTFN_IGTL_EXAMPLE_IMAGES) + "/igtlTestImage" + std::to_string(i) + ".raw"));
  if (files[0].size() != 65536) GTEST_SKIP() << "ImagerServer's test images not found in " MTFN_IGTL_EXAMPLE_IMAGES;
  const int port = test::freeLoopbackPort();
  test::ChildProcess server(
      {MTFN_IGTL_ImagerServer, std::to_string(port), "20", std::string(MTFN_IGTL_EXAMPLE_IMAGES) + "/"});
  auto store = std::make_shared<DeviceStore>();
  IgtlClient client(loopback(port), store);
  client.start();
  ASSERT_TRUE(test::waitUntil([&] { return messagesOf(*store, "ImagerClient", "IMAGE") >= 6; }, 30))
      << client.stats().lastError;
  client.stop();
  const auto s = store->latest("ImagerClient", "IMAGE");
  ASSERT_TRUE(s && s->image);
  const ImageContent& im = *s->image;
  EXPECT_EQ(im.size[0], 256);
  EXPECT_EQ(im.size[1], 256);
  EXPECT_EQ(im.pixels.type(), CV_8UC1);
  EXPECT_NEAR(im.spacing[2], 5.0, 1e-6);
  const std::string got(reinterpret_cast<const char*>(im.pixels.data), 65536);
  bool matches = false;
  for (const auto& f : files) matches = matches || f == got;
  EXPECT_TRUE(matches) << "the frame is none of ImagerServer's five test images";
  const auto c = countersOf(*store, "ImagerClient", "IMAGE");
  EXPECT_EQ(c.badCrc, 0u);
  EXPECT_EQ(c.malformed, 0u);
#endif
}

TEST(IGTLClient, HandBuiltStreamWithEveryKindOfTroubleStaysInSync) {
  test::TestListener listener;
  auto store = std::make_shared<DeviceStore>();
  IgtlClient client(loopback(listener.port()), store);
  client.start();
  int fd = listener.accept(5000);
  ASSERT_GE(fd, 0);
  const Mat4 A = makeRigid(rotationFromEulerXYZ(Vec3(0.1, 0.2, 0.3)), Vec3(1, 2, 3));
  const Mat4 B = makeRigid(rotationFromEulerXYZ(Vec3(-0.4, 0.5, 0.6)), Vec3(-10, 20, 30));
  std::vector<uint8_t> stream;
  auto add = [&](const std::vector<uint8_t>& m) { stream.insert(stream.end(), m.begin(), m.end()); };
  add(test::handMessage(1, "TRANSFORM", "NeedleToTracker", 1ull << 32, test::handTransformContent(A)));
  add(test::handMessage(2, "TRANSFORM", "StylusToTracker", 2ull << 32, test::handTransformContent(B),
                        {{"TransformStatus", "MISSING"}}, 9));
  // An unknown type, version 2, with metadata: skipped by its body size.
  add(test::handMessage(2, "FOOBAR", "Whatever", 0, std::vector<uint8_t>(1000, 0x55), {{"k", "v"}}));
  // A bad CRC: dropped, counted.
  auto bad = test::handMessage(1, "TRANSFORM", "NeedleToTracker", 3ull << 32, test::handTransformContent(B));
  bad.back() ^= 0xff;
  add(bad);
  // Version 2 with metadata sizes that do not add up (CRC right): malformed, counted.
  auto broken = test::handMessage(2, "TRANSFORM", "ProbeToTracker", 0, test::handTransformContent(A),
                                  {{"TransformStatus", "OK"}});
  {
    Bytes fix; // METADATA_SIZE one short of its 17 bytes, then a fresh CRC over the altered body
    broken[58 + 7] -= 1;
    fix.u64(test::bitwiseCrc64(broken.data() + 58, broken.size() - 58));
    std::copy(fix.v.begin(), fix.v.end(), broken.begin() + 50);
  }
  add(broken);
  // A version-3 header (unknown framing): skipped by its body size.
  add(test::handMessage(3, "TRANSFORM", "NeedleToTracker", 0, test::handTransformContent(B)));
  // STATUS, STRING, POSITION, TDATA, all hand-built.
  add(test::handMessage(1, "STATUS", "Tracker", 0,
                        Bytes().u16(13).u64(7).fixed("NoTool", 20).raw("Needle out of field").u8(0).v));
  add(test::handMessage(1, "STRING", "Info", 0, Bytes().u16(3).u16(5).raw("hello").v));
  add(test::handMessage(1, "POSITION", "PointerToTracker", 0,
                        Bytes().f32(4).f32(5).f32(6).f32(0).f32(0).f32(0).f32(1).v));
  {
    Bytes td;
    td.fixed("Tool0", 20).u8(2).u8(0).raw(test::handTransformContent(A));
    td.fixed("Tool1", 20).u8(2).u8(0).raw(test::handTransformContent(B));
    add(test::handMessage(1, "TDATA", "Tracker", 0, td.v));
  }
  // The stream is still in sync: the next transform arrives.
  add(test::handMessage(1, "TRANSFORM", "NeedleToTracker", 4ull << 32, test::handTransformContent(B)));
  // Sent in small pieces to exercise partial reads.
  for (size_t off = 0; off < stream.size(); off += 333) {
    ASSERT_TRUE(test::sendAll(
        fd, std::vector<uint8_t>(stream.begin() + off, stream.begin() + std::min(stream.size(), off + 333))));
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ASSERT_TRUE(test::waitUntil([&] { return messagesOf(*store, "NeedleToTracker", "TRANSFORM") == 2; }, 10));
  ASSERT_TRUE(test::waitUntil([&] { return messagesOf(*store, "Tracker", "TDATA") == 1; }, 10));
  const auto needle = store->latest("NeedleToTracker", "TRANSFORM");
  ASSERT_TRUE(needle && needle->transform);
  EXPECT_LT((*needle->transform - B).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_DOUBLE_EQ(needle->senderTime, 4.0);
  EXPECT_EQ(needle->sequence, 2u);
  const auto stylus = store->latest("StylusToTracker");
  ASSERT_TRUE(stylus && stylus->transform);
  EXPECT_EQ(stylus->headerVersion, 2);
  EXPECT_EQ(stylus->toolStatus, "MISSING");
  EXPECT_EQ(stylus->metadata.at("TransformStatus").value, "MISSING");
  const auto status = store->latest("Tracker", "STATUS");
  ASSERT_TRUE(status && status->status);
  EXPECT_EQ(status->status->code, 13);
  EXPECT_EQ(status->status->message, "Needle out of field");
  EXPECT_EQ(store->latest("Info")->text->text, "hello");
  EXPECT_LT((store->latest("PointerToTracker")->transform->topRightCorner<3, 1>() - Vec3(4, 5, 6)).norm(), 1e-6);
  const auto td = store->latest("Tracker", "TDATA");
  ASSERT_EQ(td->trackingData.size(), 2u);
  EXPECT_EQ(td->trackingData[1].name, "Tool1");
  EXPECT_LT((td->trackingData[0].matrix - A).cwiseAbs().maxCoeff(), 1e-5);

  EXPECT_EQ(countersOf(*store, "NeedleToTracker", "TRANSFORM").badCrc, 1u);
  EXPECT_EQ(countersOf(*store, "NeedleToTracker", "TRANSFORM").skippedUnknown, 1u); // the version-3 one
  EXPECT_EQ(countersOf(*store, "Whatever", "FOOBAR").skippedUnknown, 1u);
  const auto probe = countersOf(*store, "ProbeToTracker", "TRANSFORM");
  EXPECT_EQ(probe.malformed, 1u);
  EXPECT_NE(probe.lastError.find("METADATA"), std::string::npos) << probe.lastError;
  ClientStats st = client.stats();
  EXPECT_EQ(st.connects, 1u);
  EXPECT_EQ(st.badCrc, 1u);
  EXPECT_EQ(st.malformed, 1u);
  EXPECT_EQ(st.skippedUnknown, 2u);
  EXPECT_EQ(st.messages, 7u); // 2 needle, stylus, status, string, position, tdata

  // A body size of a gigabyte: not allocated, not skipped; the connection is dropped and
  // the client comes back.
  Bytes huge;
  huge.u16(1).fixed("IMAGE", 12).fixed("Image_Reference", 20).u64(0).u64(1ull << 30).u64(0);
  ASSERT_TRUE(test::sendAll(fd, huge.v));
  int fd2 = listener.accept(10000);
  ASSERT_GE(fd2, 0) << "no reconnection after the oversized message";
  test::closeFd(fd);
  st = client.stats();
  EXPECT_EQ(st.oversized, 1u);
  EXPECT_EQ(countersOf(*store, "Image_Reference", "IMAGE").malformed, 1u);

  // Garbage where a header should be: out of sync, reconnect.
  ASSERT_TRUE(test::sendAll(fd2, std::vector<uint8_t>(200, 0xAB)));
  int fd3 = listener.accept(10000);
  ASSERT_GE(fd3, 0) << "no reconnection after garbage";
  test::closeFd(fd2);
  EXPECT_EQ(client.stats().outOfSync, 1u);

  // A message cut short, then the peer goes: truncated, reconnect, and data flows again.
  auto whole = test::handMessage(1, "TRANSFORM", "NeedleToTracker", 5ull << 32, test::handTransformContent(A));
  ASSERT_TRUE(test::sendAll(fd3, std::vector<uint8_t>(whole.begin(), whole.begin() + 80)));
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  test::closeFd(fd3);
  int fd4 = listener.accept(10000);
  ASSERT_GE(fd4, 0) << "no reconnection after a truncated message";
  ASSERT_TRUE(test::sendAll(fd4, whole));
  ASSERT_TRUE(test::waitUntil([&] { return messagesOf(*store, "NeedleToTracker", "TRANSFORM") == 3; }, 10));
  EXPECT_DOUBLE_EQ(store->latest("NeedleToTracker", "TRANSFORM")->senderTime, 5.0);
  st = client.stats();
  EXPECT_EQ(st.truncated, 1u);
  EXPECT_EQ(st.connects, 4u);
  client.stop();
  test::closeFd(fd4);
}

TEST(IGTLClient, ServerRestartMidStreamReconnectsWithinAGenerousBound) {
  int port = 0;
  auto store = std::make_shared<DeviceStore>();
  std::unique_ptr<IgtlClient> client;
  {
    test::TestListener first;
    port = first.port();
    client = std::make_unique<IgtlClient>(loopback(port), store);
    client->start();
    const int fd = first.accept(5000);
    ASSERT_GE(fd, 0);
    for (int i = 1; i <= 5; ++i)
      ASSERT_TRUE(test::sendAll(fd, test::handMessage(1, "TRANSFORM", "NeedleToTracker", uint64_t(i) << 32,
                                                      test::handTransformContent(Mat4::Identity()))));
    ASSERT_TRUE(test::waitUntil([&] { return messagesOf(*store, "NeedleToTracker", "TRANSFORM") == 5; }, 10));
    test::closeFd(fd);
  } // the server is gone; the client retries with back-off
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  test::TestListener second(port);
  const auto restarted = std::chrono::steady_clock::now();
  const int fd = second.accept(20000);
  ASSERT_GE(fd, 0) << "the client did not come back to the restarted server";
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - restarted).count();
  std::printf("[ figure ] reconnection after a server restart: %.3f s after the server listened again (goal <= 1 s)\n",
              seconds);
  ASSERT_TRUE(test::sendAll(fd, test::handMessage(1, "TRANSFORM", "NeedleToTracker", 6ull << 32,
                                                  test::handTransformContent(Mat4::Identity()))));
  ASSERT_TRUE(test::waitUntil([&] { return messagesOf(*store, "NeedleToTracker", "TRANSFORM") == 6; }, 10));
  EXPECT_GE(client->stats().connects, 2u);
  client->stop();
  test::closeFd(fd);
}

TEST(IGTLClient, StorePollsWithoutCopyingWhenNothingIsNew) {
  DeviceStore store;
  DeviceSample s;
  s.deviceName = "NeedleToTracker";
  s.type = "TRANSFORM";
  s.transform = makeTranslation(Vec3(1, 2, 3));
  s.received = SteadyClock::now();
  uint64_t seen = 0;
  EXPECT_FALSE(store.latestIfNewer("NeedleToTracker", "TRANSFORM", seen));
  store.put(s, 106);
  const uint64_t g = store.generation();
  auto got = store.latestIfNewer("NeedleToTracker", "TRANSFORM", seen);
  ASSERT_TRUE(got);
  EXPECT_EQ(seen, 1u);
  EXPECT_GE(got->stored, got->received);
  EXPECT_FALSE(store.latestIfNewer("NeedleToTracker", "TRANSFORM", seen));
  s.transform = makeTranslation(Vec3(4, 5, 6));
  store.put(s, 106);
  EXPECT_EQ(store.generation(), g + 1);
  got = store.latestIfNewer("NeedleToTracker", "TRANSFORM", seen);
  ASSERT_TRUE(got);
  EXPECT_EQ(got->sequence, 2u);
  EXPECT_DOUBLE_EQ((*got->transform)(2, 3), 6.0);
}
