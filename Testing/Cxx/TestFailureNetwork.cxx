// Failure injection on the network (Docs/BadInput.md), real sockets on loopback: a server
// that accepts and then stalls (between messages and inside one), clients that connect and
// never read (or send half a header and stop), and our replay server restarted while it
// streams images. A server restart between messages is TestIGTLClient's
// ServerRestartMidStreamReconnectsWithinAGenerousBound and a stream cut inside a message its
// HandBuiltStreamWithEveryKindOfTroubleStaysInSync; they are not repeated here.
// Oracles: counters and flags the program reports (stalls, stale_tool, stalledClients,
// dropped), bounds on queued bytes, frames compared pixel for pixel; no timings.
#include "TestIGTLSupport.h"
#include "TestSupport.h"

#include "IO/CaseIO.h"
#include "Navigation/NavigationSession.h"
#include "OpenIGTLink/IgtlClient.h"
#include "OpenIGTLink/IgtlServer.h"
#include "OpenIGTLink/MessageContent.h"
#include "OpenIGTLink/MessageHeader.h"
#include "OpenIGTLink/NavigationFeed.h"

#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <functional>
#include <mutex>
#include <thread>

using namespace mtfn;
using namespace mtfn::igtlink;

namespace {

ClientOptions loopback(int port, int stallMs) {
  ClientOptions o;
  o.port = port;
  o.initialBackoffMs = 20;
  o.maxBackoffMs = 200;
  o.requestVersion2 = false;
  o.stallTimeoutMs = stallMs;
  return o;
}

uint64_t messagesOf(const DeviceStore& store, const std::string& device, const std::string& type) {
  for (const auto& r : store.report())
    if (r.deviceName == device && r.type == type) return r.counters.messages;
  return 0;
}

std::vector<uint8_t> needleMessage(int i) {
  Mat4 m = Mat4::Identity();
  m.topRightCorner<3, 1>() = Vec3(i, 0, 0);
  return test::handMessage(1, "TRANSFORM", "NeedleToTracker", uint64_t(i) << 32, test::handTransformContent(m));
}

/// A navigation session without CT or shot: enough for the tool's staleness.
NavigationConfig sessionConfig() {
  NavigationConfig c;
  c.carm.width = c.carm.height = 256;
  c.carm.sid = 1000;
  c.carm.pixelSpacing = Vec2(1, 1);
  c.frame = readFrame(std::string(MTFN_SOURCE_DIR) + "/Resources/Frames/MountingFrame19.frame.json");
  return c;
}

/// Accept every connection the client makes (after a stall it reconnects, and may stall
/// again before this thread gets to it) and send each one `bytes`, until done() or 20 s.
bool serveEachConnection(test::TestListener& server, const std::vector<uint8_t>& bytes, std::vector<int>& fds,
                         const std::function<bool()>& done) {
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(20)) {
    const int fd = server.accept(50);
    if (fd >= 0) {
      fds.push_back(fd);
      test::sendAll(fd, bytes);
    }
    if (done()) return true;
  }
  return false;
}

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

// A server that accepts, sends a few transforms and then says nothing while keeping the
// connection open: the navigation loop keeps running and flags the tool stale, the client
// drops the connection after its stall timeout and reconnects, and the tool is fresh again
// once the restarted stream delivers.
TEST(FailureNetwork, StalledServerFlagsTheToolStaleAndIsReconnected) {
  test::TestListener server;
  auto store = std::make_shared<DeviceStore>();
  IgtlClient client(loopback(server.port(), 400), store);
  NavigationSession session(sessionConfig(), nullptr);
  NavigationFeed feed(store, session);
  client.start();
  const int first = server.accept(5000);
  ASSERT_GE(first, 0);
  for (int i = 1; i <= 3; ++i) ASSERT_TRUE(test::sendAll(first, needleMessage(i)));
  // The loop below is the navigation loop: it must keep turning whatever the server does.
  bool fresh = false, stale = false;
  ASSERT_TRUE(test::waitUntil(
      [&] {
        const auto p = feed.poll();
        if (p.tool) fresh = true;
        stale = fresh && session.state().hasFlag("stale_tool");
        return stale;
      },
      20))
      << "the tool never went stale while the server was silent";
  const ClientStats st = client.stats();
  std::vector<int> later;
  ASSERT_TRUE(serveEachConnection(server, needleMessage(4), later, [&] {
    feed.poll();
    return !session.state().hasFlag("stale_tool");
  })) << "no reconnection after the stall, or the tool stayed stale after the stream came back";
  EXPECT_GE(client.stats().stalls, 1u);
  const std::string why = client.stats().lastError + " / " + st.lastError;
  EXPECT_NE(why.find("no data for 400 ms"), std::string::npos) << why;
  EXPECT_EQ(client.stats().truncated, 0u);
  EXPECT_GE(client.stats().connects, 2u);
  EXPECT_GE(messagesOf(*store, "NeedleToTracker", "TRANSFORM"), 4u);
  client.stop(); // returns although the first server still holds its end open
  test::closeFd(first);
  for (int fd : later) test::closeFd(fd);
}

// Stalled inside a message (the header and half a body sent): the connection is dropped as
// a stall and a cut message, nothing half-read is stored, the next connection is in sync.
TEST(FailureNetwork, ServerStalledInsideAMessageIsDroppedAndReconnectedInSync) {
  test::TestListener server;
  auto store = std::make_shared<DeviceStore>();
  IgtlClient client(loopback(server.port(), 300), store);
  client.start();
  const int first = server.accept(5000);
  ASSERT_GE(first, 0);
  ASSERT_TRUE(test::sendAll(first, needleMessage(1)));
  const std::vector<uint8_t> m = needleMessage(2);
  ASSERT_TRUE(test::sendAll(first, std::vector<uint8_t>(m.begin(), m.begin() + 58 + 20)));
  std::vector<int> later;
  ASSERT_TRUE(serveEachConnection(server, needleMessage(3), later, [&] {
    return messagesOf(*store, "NeedleToTracker", "TRANSFORM") >= 2;
  })) << "no reconnection after a stall inside a message";
  const ClientStats st = client.stats();
  EXPECT_GE(st.stalls, 1u);
  EXPECT_EQ(st.truncated, 1u); // the half message only; later connections stall between messages
  EXPECT_EQ(store->latest("NeedleToTracker")->transform->coeff(0, 3), 3.0) << "the half message was stored";
  client.stop();
  test::closeFd(first);
  for (int fd : later) test::closeFd(fd);
}

// Clients that connect and never read, or send half a header and stop: the reading client
// gets every frame, every queue stays within its bound the whole time, and the stalled
// clients are disconnected and counted.
TEST(FailureNetwork, ClientsThatNeverReadAreBoundedThenDisconnected) {
  ServerOptions o;
  o.port = 0;
  o.maxQueuedBytesPerClient = 8u << 20;
  o.maxClientStallMs = 1000;
  IgtlServer server(o);
  server.start();
  std::vector<int> silent;
  for (int i = 0; i < 4; ++i) silent.push_back(connectRaw(server.port()));
  const int halfHeader = connectRaw(server.port());
  const auto hello = test::handMessage(1, "GET_STATUS", "", 0, {});
  ASSERT_TRUE(test::sendAll(halfHeader, std::vector<uint8_t>(hello.begin(), hello.begin() + 20)));
  auto store = std::make_shared<DeviceStore>();
  ClientOptions co = loopback(server.port(), 0);
  co.requestVersion2 = true;
  IgtlClient reader(co, store);
  reader.start();
  ASSERT_TRUE(test::waitUntil([&] { return server.clientCount() == 6; }, 10));
  ImageContent im;
  im.pixels = cv::Mat(512, 512, CV_8UC1, cv::Scalar(3));
  const int frames = 160; // 40 MB: beyond the silent clients' socket buffers and queues
  size_t worstQueued = 0;
  for (int i = 1; i <= frames; ++i) {
    im.pixels.at<uint8_t>(7, 7) = uint8_t(i);
    server.broadcast({"IMAGE", "Image_Reference", timestampFromSeconds(i), encodeImage(im), {}, 0});
    for (const auto& c : server.stats().clients) worstQueued = std::max(worstQueued, c.queuedBytes);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_TRUE(test::waitUntil([&] { return messagesOf(*store, "Image_Reference", "IMAGE") == uint64_t(frames); }, 30))
      << messagesOf(*store, "Image_Reference", "IMAGE") << " of " << frames;
  EXPECT_EQ(store->latest("Image_Reference")->image->pixels.at<uint8_t>(7, 7), uint8_t(frames));
  EXPECT_LE(worstQueued, o.maxQueuedBytesPerClient);
  ASSERT_TRUE(test::waitUntil([&] { return server.stats().stalledClients == 5; }, 20))
      << server.stats().stalledClients << " of 5 stalled clients disconnected";
  EXPECT_EQ(server.clientCount(), 1u);
  reader.stop();
  for (int fd : silent) test::closeFd(fd);
  test::closeFd(halfHeader);
  server.stop();
}

// Our replay server stopped and started again on the same port while it streams images
// (a PlusServer restart): the client comes back by itself and every frame it stores is
// whole and the one sent, none corrupted or out of order.
TEST(FailureNetwork, ReplayServerRestartMidImageStream) {
  const int port = test::freeLoopbackPort();
  ServerOptions o;
  o.port = port;
  auto store = std::make_shared<DeviceStore>();
  std::vector<int> seen; // frame numbers stored, in order
  std::mutex seenMutex;
  ClientOptions co = loopback(port, 0);
  co.requestVersion2 = true;
  IgtlClient client(co, store);
  client.setObserver([&](const std::shared_ptr<const DeviceSample>& s) {
    if (!s->image) return;
    const cv::Mat& p = s->image->pixels;
    const int n = p.at<uint16_t>(0, 0);
    bool whole = true;
    for (int v = 0; v < p.rows && whole; ++v)
      for (int u = 0; u < p.cols; ++u)
        if (p.at<uint16_t>(v, u) != uint16_t(n + u + v)) {
          whole = false;
          break;
        }
    std::lock_guard<std::mutex> lock(seenMutex);
    seen.push_back(whole ? n : -1);
  });
  auto frame = [](int n) {
    ImageContent im;
    im.pixels = cv::Mat(480, 640, CV_16UC1);
    for (int v = 0; v < 480; ++v)
      for (int u = 0; u < 640; ++u) im.pixels.at<uint16_t>(v, u) = uint16_t(n + u + v);
    return OutgoingMessage{"IMAGE", "Image_Reference", timestampFromSeconds(n), encodeImage(im), {}, 0};
  };
  int sent = 0;
  {
    IgtlServer first(o);
    first.start();
    client.start();
    ASSERT_TRUE(test::waitUntil([&] { return first.clientCount() == 1; }, 10));
    for (int i = 0; i < 20; ++i) {
      first.broadcast(frame(++sent));
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  } // stopped with frames possibly in flight
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  IgtlServer second(o);
  second.start();
  ASSERT_TRUE(test::waitUntil([&] { return second.clientCount() == 1; }, 20)) << "the client did not come back";
  const int resumedAt = sent + 1;
  for (int i = 0; i < 20; ++i) {
    second.broadcast(frame(++sent));
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_TRUE(test::waitUntil(
      [&] {
        std::lock_guard<std::mutex> lock(seenMutex);
        return !seen.empty() && seen.back() == sent;
      },
      20));
  client.stop();
  second.stop();
  std::lock_guard<std::mutex> lock(seenMutex);
  int last = 0, afterRestart = 0;
  for (int n : seen) {
    EXPECT_GT(n, 0) << "a corrupted frame was stored";
    EXPECT_GT(n, last) << "frames out of order";
    last = n;
    if (n >= resumedAt) ++afterRestart;
  }
  EXPECT_EQ(afterRestart, 20) << "frames lost after the restart (the queue is far from full)";
  EXPECT_GE(client.stats().connects, 2u);
  for (const auto& r : store->report()) {
    EXPECT_EQ(r.counters.badCrc, 0u);
    EXPECT_EQ(r.counters.malformed, 0u);
  }
}

} // namespace
