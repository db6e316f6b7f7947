// The OpenIGTLink server: read by Debian's ReceiveClient (libOpenIGTLink 1.11, checks our
// CRC), by hand-built version-2 requests (GET_STATUS, STT_TDATA) whose answers are parsed
// byte by byte, by our client in versions 1 and 2 side by side, and next to a client that
// never reads (bounded queue, the others unaffected).
#include "TestIGTLSupport.h"
#include "TestSupport.h"

#include "Core/Error.h"

#include "OpenIGTLink/IgtlClient.h"
#include "OpenIGTLink/IgtlServer.h"
#include "OpenIGTLink/MessageContent.h"

#include <gtest/gtest.h>

#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <arpa/inet.h>
#include <chrono>
#include <cstring>
#include <iostream>
#include <regex>
#include <thread>

using namespace mtfn;
using namespace mtfn::igtlink;
using mtfn::test::Bytes;

namespace {

ServerOptions ephemeral() {
  ServerOptions o;
  o.port = 0;
  return o;
}

ClientOptions clientOf(const IgtlServer& server, bool v2) {
  ClientOptions o;
  o.port = server.port();
  o.requestVersion2 = v2;
  o.initialBackoffMs = 20;
  return o;
}

uint64_t messagesOf(const DeviceStore& store, const std::string& device, const std::string& type) {
  for (const auto& r : store.report())
    if (r.deviceName == device && r.type == type) return r.counters.messages;
  return 0;
}

Mat4 poseNumber(int i) { return makeRigid(rotationFromEulerXYZ(Vec3(0.01 * i, 0.2, -0.1)), Vec3(i, 2.5 * i, -i)); }

/// A raw TCP connection to the server.
int connectRaw(int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(static_cast<uint16_t>(port));
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

/// Read exactly n bytes within 5 s.
bool readRaw(int fd, uint8_t* p, size_t n) {
  size_t off = 0;
  while (off < n) {
    pollfd pf{fd, POLLIN, 0};
    if (::poll(&pf, 1, 5000) <= 0) return false;
    const ssize_t r = ::recv(fd, p + off, n - off, 0);
    if (r <= 0) return false;
    off += size_t(r);
  }
  return true;
}

struct RawMessage {
  uint16_t version = 0;
  std::string type, device;
  std::vector<uint8_t> body;
  bool crcOk = false;
};

/// One message read and taken apart by hand (header offsets from the specification).
bool readMessage(int fd, RawMessage& m) {
  uint8_t h[58];
  if (!readRaw(fd, h, 58)) return false;
  auto be = [&](int off, int n) {
    uint64_t x = 0;
    for (int i = 0; i < n; ++i) x = (x << 8) | h[off + i];
    return x;
  };
  m.version = static_cast<uint16_t>(be(0, 2));
  m.type = std::string(reinterpret_cast<char*>(h + 2), strnlen(reinterpret_cast<char*>(h + 2), 12));
  m.device = std::string(reinterpret_cast<char*>(h + 14), strnlen(reinterpret_cast<char*>(h + 14), 20));
  m.body.resize(be(42, 8));
  if (!m.body.empty() && !readRaw(fd, m.body.data(), m.body.size())) return false;
  m.crcOk = test::bitwiseCrc64(m.body.data(), m.body.size()) == be(50, 8);
  return true;
}

} // namespace

TEST(IGTLServer, DebianReceiveClientReadsOurTransformsAndImageWithItsCrcCheck) {
#ifndef MTFN_IGTL_ReceiveClient
  GTEST_SKIP() << "openigtlink-examples sources were not found at configure time";
#else
  IgtlServer server(ephemeral());
  server.start();
  test::TempDir tmp;
  const std::string log = tmp.file("receive_client.log");
  test::ChildProcess peer({MTFN_IGTL_ReceiveClient, "127.0.0.1", std::to_string(server.port())}, log);
  ASSERT_TRUE(test::waitUntil([&] { return server.clientCount() == 1; }, 10));
  const int n = 5;
  for (int i = 1; i <= n; ++i)
    server.broadcast(
        {"TRANSFORM", "NeedleToTracker", timestampFromSeconds(100 + i), encodeTransform(poseNumber(i)), {}, 0});
  ImageContent im;
  im.pixels = cv::Mat(240, 320, CV_8UC1);
  for (int r = 0; r < 240; ++r)
    for (int c = 0; c < 320; ++c) im.pixels.at<uint8_t>(r, c) = uint8_t(r + c);
  im.spacing = Vec3(0.3, 0.3, 1);
  server.broadcast({"IMAGE", "Image_Reference", timestampFromSeconds(106), encodeImage(im), {}, 0});
  ASSERT_TRUE(test::waitUntil([&] { return test::readFileBytes(log).find("Dimensions") != std::string::npos; }, 10))
      << test::readFileBytes(log);
  server.stop();
  peer.stop();
  const std::string out = test::readFileBytes(log);
  if (getenv("MTFN_DUMP")) std::cout << out;
  // ReceiveClient prints a TRANSFORM's matrix only when libOpenIGTLink's CRC check passes.
  size_t received = 0, printed = 0;
  for (size_t p = 0; (p = out.find("Receiving TRANSFORM data type.", p)) != std::string::npos; ++p) ++received;
  const std::regex row(R"(=+\s*\n\s*(-?[0-9.e+-]+),\s*(-?[0-9.e+-]+),\s*(-?[0-9.e+-]+),\s*(-?[0-9.e+-]+))");
  std::vector<double> firstRows;
  for (auto it = std::sregex_iterator(out.begin(), out.end(), row); it != std::sregex_iterator(); ++it) {
    ++printed;
    firstRows.push_back(std::stod((*it)[4]));
  }
  EXPECT_EQ(received, size_t(n)) << out;
  EXPECT_EQ(printed, size_t(n)) << out;
  for (size_t i = 0; i < firstRows.size(); ++i) EXPECT_NEAR(firstRows[i], poseNumber(int(i) + 1)(0, 3), 1e-3) << out;
  EXPECT_NE(out.find("Device Name           : Image_Reference"), std::string::npos) << out;
  EXPECT_NE(out.find("Dimensions            : (320, 240, 1)"), std::string::npos) << out;
  EXPECT_NE(out.find("Spacing               : (0.3, 0.3, 1)"), std::string::npos) << out;
#endif
}

TEST(IGTLServer, AnswersAHandBuiltVersion2GetStatusInVersion2AndServesTrackingDataOnRequest) {
  IgtlServer server(ephemeral());
  server.start();
  const int fd = connectRaw(server.port());
  ASSERT_GE(fd, 0);
  ASSERT_TRUE(test::sendAll(fd, test::handMessage(2, "GET_STATUS", "", 0, {})));
  RawMessage m;
  ASSERT_TRUE(readMessage(fd, m));
  EXPECT_EQ(m.version, 2);
  EXPECT_EQ(m.type, "STATUS");
  EXPECT_TRUE(m.crcOk);
  ASSERT_GE(m.body.size(), 12u + 30u);
  EXPECT_EQ(m.body[1], 12);     // EXT_HEADER_SIZE
  EXPECT_EQ(m.body[12 + 1], 1); // STATUS code 1 = OK
  // STT_TDATA (resolution i32, coordinate name char[32]) in version 2 -> RTS_TDATA, then TDATA.
  ASSERT_TRUE(
      test::sendAll(fd, test::handMessage(2, "STT_TDATA", "Tracker", 0, Bytes().u32(0).fixed("Tracker", 32).v)));
  ASSERT_TRUE(readMessage(fd, m));
  EXPECT_EQ(m.type, "RTS_TDATA");
  EXPECT_TRUE(m.crcOk);
  ASSERT_TRUE(
      test::waitUntil([&] { return !server.stats().clients.empty() && server.stats().clients[0].trackingData; }, 5));
  server.broadcast({"TDATA", "Tracker", 0, encodeTrackingData({{"NeedleToTracker", 2, poseNumber(3)}}), {}, 0},
                   Audience::TrackingDataSubscribers);
  server.broadcast(
      {"TRANSFORM", "NeedleToTracker", 0, encodeTransform(poseNumber(3)), {{"TransformStatus", {3, "OK"}}}, 0});
  ASSERT_TRUE(readMessage(fd, m));
  EXPECT_EQ(m.type, "TDATA");
  EXPECT_EQ(m.version, 2);
  ASSERT_EQ(m.body.size(), 12u + 70u + 2u); // extended header, one element, INDEX_COUNT 0
  EXPECT_EQ(std::string(reinterpret_cast<char*>(&m.body[12])), "NeedleToTracker");
  ASSERT_TRUE(readMessage(fd, m));
  EXPECT_EQ(m.type, "TRANSFORM");
  // Metadata written out: INDEX_COUNT 1, KEY_SIZE 15, ENCODING 3, VALUE_SIZE 2, key, value.
  const std::vector<uint8_t> tail(m.body.end() - (2 + 8 + 15 + 2), m.body.end());
  const auto expected = Bytes().u16(1).u16(15).u16(3).u32(2).raw("TransformStatus").raw("OK").v;
  EXPECT_EQ(tail, expected);
  ::close(fd);
  server.stop();
}

TEST(IGTLServer, Version1AndVersion2ClientsSideBySideEachInItsVersion) {
  IgtlServer server(ephemeral());
  server.start();
  auto s1 = std::make_shared<DeviceStore>(), s2 = std::make_shared<DeviceStore>();
  IgtlClient c1(clientOf(server, false), s1), c2(clientOf(server, true), s2);
  c1.start();
  c2.start();
  ASSERT_TRUE(test::waitUntil(
      [&] {
        const auto st = server.stats();
        int v2 = 0;
        for (const auto& c : st.clients) v2 += c.headerVersion == 2;
        return st.clients.size() == 2 && v2 == 1;
      },
      10));
  for (int i = 1; i <= 20; ++i) {
    const bool ok = i % 4 != 0;
    const OutgoingMessage m{"TRANSFORM",
                            "NeedleToTracker",
                            timestampFromSeconds(i),
                            encodeTransform(poseNumber(i)),
                            {{"TransformStatus", {3, ok ? "OK" : "MISSING"}}},
                            0};
    // As PlusServer with valid transforms only for version 1: an invalid one goes to v2 only.
    server.broadcast(m, ok ? Audience::All : Audience::Version2Only);
  }
  ASSERT_TRUE(test::waitUntil([&] { return messagesOf(*s2, "NeedleToTracker", "TRANSFORM") == 20; }, 10));
  ASSERT_TRUE(test::waitUntil([&] { return messagesOf(*s1, "NeedleToTracker", "TRANSFORM") == 15; }, 10));
  const auto a = s1->latest("NeedleToTracker"), b = s2->latest("NeedleToTracker");
  EXPECT_EQ(a->headerVersion, 1);
  EXPECT_EQ(a->toolStatus, "");
  EXPECT_DOUBLE_EQ(a->senderTime, 19.0);
  EXPECT_EQ(b->headerVersion, 2);
  EXPECT_EQ(b->toolStatus, "MISSING");
  EXPECT_DOUBLE_EQ(b->senderTime, 20.0);
  EXPECT_LT((*b->transform - poseNumber(20)).cwiseAbs().maxCoeff(), 1e-4);
  EXPECT_TRUE(s2->latest("", "STATUS").has_value()); // the answer to its version-2 GET_STATUS
  c1.stop();
  c2.stop();
  server.stop();
}

TEST(IGTLServer, AClientThatNeverReadsNeitherBlocksOthersNorGrowsMemory) {
  ServerOptions o = ephemeral();
  o.maxQueuedBytesPerClient = 16u << 20; // the reader may stall ~0.3 s on a loaded machine without a loss
  IgtlServer server(o);
  server.start();
  const int silent = connectRaw(server.port()); // connects and never reads
  ASSERT_GE(silent, 0);
  auto store = std::make_shared<DeviceStore>();
  IgtlClient reader(clientOf(server, true), store);
  reader.start();
  ASSERT_TRUE(test::waitUntil([&] { return server.clientCount() == 2; }, 10));
  ImageContent im;
  im.pixels = cv::Mat(512, 512, CV_8UC1, cv::Scalar(7));
  const int frames = 200; // 50 MB in all: beyond the silent client's socket buffers and 16 MB queue
  for (int i = 1; i <= frames; ++i) {
    im.pixels.at<uint8_t>(0, 0) = uint8_t(i);
    server.broadcast({"IMAGE", "Image_Reference", timestampFromSeconds(i), encodeImage(im), {}, 0});
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_TRUE(test::waitUntil([&] { return messagesOf(*store, "Image_Reference", "IMAGE") == uint64_t(frames); }, 30))
      << messagesOf(*store, "Image_Reference", "IMAGE") << " of " << frames;
  const auto st = server.stats();
  for (const auto& c : st.clients) {
    EXPECT_LE(c.queuedBytes, o.maxQueuedBytesPerClient);
    if (c.headerVersion == 2) EXPECT_EQ(c.dropped, 0u) << "the reading client lost frames";
    else EXPECT_GT(c.dropped, 0u) << "the silent client's queue was not bounded";
  }
  EXPECT_EQ(store->latest("Image_Reference")->image->pixels.at<uint8_t>(0, 0), uint8_t(frames));
  reader.stop();
  ::close(silent);
  server.stop();
}

TEST(IGTLServer, RefusesAnAddressItCannotBind) {
  ServerOptions o;
  o.address = "203.0.113.7"; // TEST-NET-3: not an address of this machine
  o.port = 0;
  EXPECT_THROW(IgtlServer server(o), InputError);
}
