#include "OpenIGTLink/IgtlClient.h"

#include "Core/Error.h"
#include "OpenIGTLink/MessageContent.h"
#include "OpenIGTLink/SampleDecoder.h"
#include "OpenIGTLink/TcpSocket.h"

#include <algorithm>
#include <chrono>

namespace mtfn::igtlink {

namespace {
/// Bodies of types we skip are read through this much memory at a time.
constexpr size_t kSkipChunk = 64 * 1024;
} // namespace

IgtlClient::IgtlClient(ClientOptions options, std::shared_ptr<DeviceStore> store)
    : options_(std::move(options)), store_(store ? std::move(store) : std::make_shared<DeviceStore>()) {}

IgtlClient::~IgtlClient() { stop(); }

void IgtlClient::start() {
  if (thread_.joinable()) return;
  stop_ = false;
  thread_ = std::thread([this] { run(); });
}

void IgtlClient::stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

ClientStats IgtlClient::stats() const {
  std::lock_guard<std::mutex> lock(statsMutex_);
  return stats_;
}

template <class F>
void IgtlClient::update(F f) {
  std::lock_guard<std::mutex> lock(statsMutex_);
  f(stats_);
}

void IgtlClient::run() {
  int backoff = options_.initialBackoffMs;
  bool hadConnection = false;
  SteadyClock::time_point droppedAt = SteadyClock::now();
  while (!stop_) {
    std::string error;
    TcpSocket socket = TcpSocket::connectTo(options_.host, options_.port, options_.connectTimeoutMs, &error);
    if (socket.valid()) {
      backoff = options_.initialBackoffMs;
      const double reconnect = std::chrono::duration<double>(SteadyClock::now() - droppedAt).count();
      update([&](ClientStats& s) {
        s.connected = true;
        s.connects += 1;
        if (hadConnection) s.lastReconnectSeconds = reconnect;
      });
      session(socket);
      socket.close();
      hadConnection = true;
      droppedAt = SteadyClock::now();
      update([&](ClientStats& s) {
        s.connected = false;
        s.disconnects += 1;
      });
      if (stop_) break;
    } else {
      update([&](ClientStats& s) {
        s.connectFailures += 1;
        s.lastError = error;
      });
    }
    // Back-off, in slices so that stop() stays prompt.
    for (int waited = 0; waited < backoff && !stop_; waited += 10)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    backoff = std::min(backoff * 2, options_.maxBackoffMs);
  }
}

void IgtlClient::session(TcpSocket& socket) {
  const uint16_t helloVersion = options_.requestVersion2 ? 2 : 1;
  if (options_.requestVersion2) {
    const auto hello = encodeMessage({"GET_STATUS", "", 0, {}, {}, 0}, 2);
    if (socket.writeAll(hello.data(), hello.size(), 1000) != IoResult::Ok) return;
  }
  for (const OutgoingMessage& m : options_.sendOnConnect) {
    const auto bytes = encodeMessage(m, helloVersion);
    if (socket.writeAll(bytes.data(), bytes.size(), 1000) != IoResult::Ok) return;
  }
  uint8_t headerBytes[kHeaderSize];
  std::vector<uint8_t> body; // reused: grows to the largest body seen (<= maxBodyBytes)
  const int stall = options_.stallTimeoutMs;
  const std::string stalled = "no data for " + std::to_string(stall) + " ms: reconnecting";
  auto lost = [&](IoResult r, size_t got, const char* where) {
    if (r == IoResult::Stopped) return;
    update([&](ClientStats& s) {
      if (got > 0 || std::string(where) == "body") s.truncated += 1;
      if (r == IoResult::TimedOut) {
        s.stalls += 1;
        s.lastError = stalled + " (inside a " + where + ")";
        return;
      }
      s.lastError =
          std::string("connection ") + (r == IoResult::Closed ? "closed" : "failed") + " while reading a " + where;
    });
  };
  while (!stop_) {
    size_t got = 0;
    IoResult r = socket.readExact(headerBytes, kHeaderSize, stop_, &got, 100, stall);
    if (r != IoResult::Ok) {
      if (got > 0) lost(r, got, "header");
      else if (r == IoResult::TimedOut)
        update([&](ClientStats& s) {
          s.stalls += 1;
          s.lastError = stalled;
        });
      else if (r != IoResult::Stopped)
        update([&](ClientStats& s) {
          s.lastError = r == IoResult::Closed ? "server closed the connection" : "read failed";
        });
      return;
    }
    if (const std::string problem = headerProblem(headerBytes); !problem.empty()) {
      update([&](ClientStats& s) {
        s.outOfSync += 1;
        s.lastError = "out of sync (" + problem + "): reconnecting";
      });
      return;
    }
    const MessageHeader h = decodeHeader(headerBytes);
    if (h.bodySize > options_.maxBodyBytes) {
      update([&](ClientStats& s) {
        s.oversized += 1;
        s.lastError = "body size " + std::to_string(h.bodySize) + " of " + h.type + " '" + h.deviceName +
                      "' exceeds the limit of " + std::to_string(options_.maxBodyBytes) + " bytes: reconnecting";
      });
      store_->countMalformed(h.deviceName, h.type, h.version,
                             "body size " + std::to_string(h.bodySize) + " above the limit");
      return;
    }
    const size_t size = static_cast<size_t>(h.bodySize);
    if (!isDecodedType(h.type) || (h.version != 1 && h.version != 2)) {
      uint8_t chunk[kSkipChunk];
      size_t left = size;
      while (left > 0) {
        const size_t n = std::min(left, kSkipChunk);
        r = socket.readExact(chunk, n, stop_, &got, 100, stall);
        if (r != IoResult::Ok) return lost(r, got, "body");
        left -= n;
      }
      store_->countSkipped(h.deviceName, h.type, h.version);
      update([&](ClientStats& s) { s.skippedUnknown += 1; });
      continue;
    }
    if (body.size() < size) body.resize(size);
    r = socket.readExact(body.data(), size, stop_, &got, 100, stall);
    if (r != IoResult::Ok) return lost(r, got, "body");
    const SteadyClock::time_point received = SteadyClock::now();
    if (crc64(body.data(), size) != h.crc) {
      store_->countBadCrc(h.deviceName, h.type, h.version);
      update([&](ClientStats& s) { s.badCrc += 1; });
      continue;
    }
    DeviceSample sample;
    try {
      sample = decodeSample(h, splitBody(h.version, body.data(), size));
    } catch (const InputError& e) {
      store_->countMalformed(h.deviceName, h.type, h.version, e.what());
      update([&](ClientStats& s) {
        s.malformed += 1;
        s.lastError = h.type + " '" + h.deviceName + "': " + e.what();
      });
      continue;
    }
    sample.received = received;
    const auto stored = store_->put(std::move(sample), kHeaderSize + size);
    if (observer_) observer_(stored);
    update([&](ClientStats& s) { s.messages += 1; });
  }
}

} // namespace mtfn::igtlink
