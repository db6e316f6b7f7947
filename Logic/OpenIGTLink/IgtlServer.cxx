#include "OpenIGTLink/IgtlServer.h"

#include "Core/Error.h"
#include "OpenIGTLink/MessageContent.h"
#include "OpenIGTLink/TcpSocket.h"

#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <deque>
#include <list>

namespace mtfn::igtlink {

namespace {
using Bytes = std::shared_ptr<const std::vector<uint8_t>>;
}

struct IgtlServer::Impl {
  struct Client {
    int id = 0;
    TcpSocket socket;
    ServerClientStats stats;
    std::deque<Bytes> queue;
    size_t frontOffset = 0; // bytes of queue.front() already written
    uint8_t header[kHeaderSize];
    size_t headerGot = 0;
    MessageHeader h;
    std::vector<uint8_t> body;
    size_t bodyGot = 0;
    bool inBody = false;
    bool closing = false;
    /// When the client last took a byte, or its queue last became non-empty.
    std::chrono::steady_clock::time_point lastProgress = std::chrono::steady_clock::now();
  };

  ServerOptions options;
  TcpListener listener;
  int wakeFd = -1;
  std::atomic<bool> stopping{false};
  std::thread thread;
  mutable std::mutex mutex;
  std::list<Client> clients;
  int nextId = 1;
  ServerStats totals;

  void wake() {
    const uint64_t one = 1;
    [[maybe_unused]] ssize_t n = ::write(wakeFd, &one, sizeof one);
  }

  /// Queue bytes for one client, dropping its oldest unsent messages when over the bound.
  void enqueue(Client& c, const Bytes& bytes) {
    const size_t limit = options.maxQueuedBytesPerClient;
    while (c.stats.queuedBytes + bytes->size() > limit) {
      // The front may be half written: it must go out whole, so drop the next one.
      auto victim = c.frontOffset > 0 ? std::next(c.queue.begin()) : c.queue.begin();
      if (victim == c.queue.end()) break;
      c.stats.queuedBytes -= (*victim)->size();
      c.queue.erase(victim);
      c.stats.dropped += 1;
      totals.dropped += 1;
    }
    if (c.stats.queuedBytes + bytes->size() > limit && !c.queue.empty()) {
      c.stats.dropped += 1;
      totals.dropped += 1;
      return;
    }
    if (c.queue.empty()) c.lastProgress = std::chrono::steady_clock::now(); // its wait starts now
    c.queue.push_back(bytes);
    c.stats.queuedBytes += bytes->size();
  }

  void reply(Client& c, const OutgoingMessage& m) {
    enqueue(c, std::make_shared<const std::vector<uint8_t>>(encodeMessage(m, c.stats.headerVersion)));
  }

  void handleMessage(Client& c) {
    c.stats.received += 1;
    if (c.h.version > c.stats.headerVersion)
      c.stats.headerVersion = std::min<uint16_t>(c.h.version, options.maxHeaderVersion);
    if (crc64(c.body.data(), c.body.size()) != c.h.crc) {
      c.stats.badCrc += 1;
      return;
    }
    if (c.h.type == "GET_STATUS") {
      reply(c, {"STATUS", c.h.deviceName, 0, encodeStatus({1, 0, "", ""}), {}, 0});
    } else if (c.h.type == "STT_TDATA" || c.h.type == "STP_TDATA") {
      c.stats.trackingData = c.h.type == "STT_TDATA";
      reply(c, {"RTS_TDATA", c.h.deviceName, 0, {0}, {}, 0});
    }
    // STATUS (keep-alive) and anything else: nothing to answer.
  }

  /// Read what is available; false when the client must go.
  bool readFrom(Client& c) {
    for (;;) {
      uint8_t* dst;
      size_t want;
      if (!c.inBody) {
        dst = c.header + c.headerGot;
        want = kHeaderSize - c.headerGot;
      } else {
        dst = c.body.data() + c.bodyGot;
        want = c.body.size() - c.bodyGot;
      }
      if (want > 0) {
        const ssize_t n = ::recv(c.socket.fd(), dst, want, 0);
        if (n == 0) return false;
        if (n < 0) return errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR;
        (c.inBody ? c.bodyGot : c.headerGot) += size_t(n);
        if (size_t(n) < want) return true;
      }
      if (!c.inBody) {
        if (!headerProblem(c.header).empty()) return false; // out of sync: drop it
        c.h = decodeHeader(c.header);
        if (c.h.bodySize > options.maxClientBodyBytes) return false;
        c.body.assign(static_cast<size_t>(c.h.bodySize), 0);
        c.bodyGot = 0;
        c.inBody = true;
      } else {
        handleMessage(c);
        c.inBody = false;
        c.headerGot = 0;
      }
    }
  }

  /// Write what the socket takes; false when the client must go.
  bool writeTo(Client& c) {
    while (!c.queue.empty()) {
      const auto& front = *c.queue.front();
      const ssize_t n = ::send(c.socket.fd(), front.data() + c.frontOffset, front.size() - c.frontOffset,
                               MSG_NOSIGNAL | MSG_DONTWAIT);
      if (n < 0) return errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR;
      if (n > 0) c.lastProgress = std::chrono::steady_clock::now();
      c.frontOffset += size_t(n);
      if (c.frontOffset < front.size()) return true;
      c.stats.queuedBytes -= front.size();
      c.stats.sent += 1;
      c.queue.pop_front();
      c.frontOffset = 0;
    }
    return true;
  }

  void loop() {
    std::vector<pollfd> fds;
    std::vector<Client*> owners;
    while (!stopping) {
      fds.clear();
      owners.clear();
      fds.push_back({listener.fd(), POLLIN, 0});
      fds.push_back({wakeFd, POLLIN, 0});
      {
        std::lock_guard<std::mutex> lock(mutex);
        for (Client& c : clients) {
          fds.push_back({c.socket.fd(), short(POLLIN | (c.queue.empty() ? 0 : POLLOUT)), 0});
          owners.push_back(&c);
        }
      }
      const int rc = ::poll(fds.data(), fds.size(), 100);
      if (rc < 0 && errno != EINTR) break;
      if (rc < 0) continue; // EINTR; a timeout still checks for stalled clients below
      std::lock_guard<std::mutex> lock(mutex);
      if (fds[1].revents & POLLIN) {
        uint64_t v;
        [[maybe_unused]] ssize_t n = ::read(wakeFd, &v, sizeof v);
      }
      for (size_t i = 0; i < owners.size(); ++i) {
        Client& c = *owners[i];
        const short ev = fds[i + 2].revents;
        bool keep = true;
        if (ev & (POLLIN | POLLHUP | POLLERR)) keep = readFrom(c);
        if (keep && !c.queue.empty()) keep = writeTo(c);
        if (!keep) c.closing = true;
      }
      if (options.maxClientStallMs > 0) {
        const auto now = std::chrono::steady_clock::now();
        for (Client& c : clients) {
          if (c.closing || c.queue.empty() ||
              now - c.lastProgress < std::chrono::milliseconds(options.maxClientStallMs))
            continue;
          c.closing = true;
          totals.stalledClients += 1;
        }
      }
      for (auto it = clients.begin(); it != clients.end();) {
        if (it->closing) {
          totals.disconnected += 1;
          it = clients.erase(it);
        } else {
          ++it;
        }
      }
      if (fds[0].revents & POLLIN) {
        for (;;) {
          std::string peer;
          TcpSocket s = listener.accept(&peer);
          if (!s.valid()) break;
          if (int(clients.size()) >= options.maxClients) {
            totals.refused += 1;
            continue;
          }
          s.setNonBlocking();
          s.setNoDelay();
          clients.emplace_back();
          Client& c = clients.back();
          c.id = nextId++;
          c.socket = std::move(s);
          c.stats.id = c.id;
          c.stats.peer = peer;
          totals.accepted += 1;
        }
      }
    }
  }
};

IgtlServer::IgtlServer(ServerOptions options) : impl_(std::make_unique<Impl>()) {
  impl_->options = std::move(options);
  if (impl_->options.maxHeaderVersion < 1 || impl_->options.maxHeaderVersion > 2)
    throw InputError("server header version must be 1 or 2");
  impl_->listener = TcpListener(impl_->options.address, impl_->options.port);
  impl_->wakeFd = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (impl_->wakeFd < 0) throw ProcessingError("cannot create the server's wake-up event");
}

IgtlServer::~IgtlServer() {
  stop();
  if (impl_->wakeFd >= 0) ::close(impl_->wakeFd);
}

int IgtlServer::port() const { return impl_->listener.port(); }

void IgtlServer::start() {
  if (impl_->thread.joinable()) return;
  impl_->stopping = false;
  impl_->thread = std::thread([this] { impl_->loop(); });
}

void IgtlServer::stop() {
  impl_->stopping = true;
  impl_->wake();
  if (impl_->thread.joinable()) impl_->thread.join();
  std::lock_guard<std::mutex> lock(impl_->mutex);
  impl_->clients.clear();
}

void IgtlServer::broadcast(const OutgoingMessage& message, Audience audience) {
  auto wanted = [audience](const ServerClientStats& c) {
    return !((audience == Audience::Version2Only && c.headerVersion < 2) ||
             (audience == Audience::Version1Only && c.headerVersion >= 2) ||
             (audience == Audience::TrackingDataSubscribers && !c.trackingData));
  };
  // Encode outside the lock (a frame's copy and CRC take a while), once per version in use.
  bool need1 = false, need2 = false;
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    for (const auto& c : impl_->clients)
      if (wanted(c.stats)) (c.stats.headerVersion >= 2 ? need2 : need1) = true;
  }
  Bytes v1, v2;
  if (need1) v1 = std::make_shared<const std::vector<uint8_t>>(encodeMessage(message, 1));
  if (need2) v2 = std::make_shared<const std::vector<uint8_t>>(encodeMessage(message, 2));
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    impl_->totals.broadcasts += 1;
    for (auto& c : impl_->clients) {
      if (!wanted(c.stats)) continue;
      const bool two = c.stats.headerVersion >= 2;
      Bytes& b = two ? v2 : v1;
      if (!b) b = std::make_shared<const std::vector<uint8_t>>(encodeMessage(message, two ? 2 : 1)); // joined meanwhile
      impl_->enqueue(c, b);
    }
  }
  impl_->wake();
}

size_t IgtlServer::clientCount() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->clients.size();
}

ServerStats IgtlServer::stats() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  ServerStats s = impl_->totals;
  for (const auto& c : impl_->clients) s.clients.push_back(c.stats);
  return s;
}

} // namespace mtfn::igtlink
