#pragma once
// The OpenIGTLink client of the standalone build: one thread connects to a server
// (PlusServer, default 127.0.0.1:18944), reads messages, checks each body's CRC-64 and puts
// the decoded values into a DeviceStore; it reconnects with back-off after any loss. It
// never loses sync: a type it does not decode (or a header version above 2) is skipped by
// its body size, a bad CRC drops that message only, and a header that cannot start a
// message, a body larger than maxBodyBytes or a stream cut inside a message drop the
// connection (the next connection starts in sync). A server that stops sending is dropped
// after stallTimeoutMs and reconnected; stop() returns promptly whatever the server does.
#include "OpenIGTLink/DeviceStore.h"
#include "OpenIGTLink/MessageFraming.h"

#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace mtfn::igtlink {

struct ClientOptions {
  std::string host = "127.0.0.1";
  int port = 18944;
  int connectTimeoutMs = 1000;
  int initialBackoffMs = 50; ///< first wait after a failed connect or a drop; doubles
  int maxBackoffMs = 1000;   ///< ... up to this
  /// A connection that delivers no byte for this long is taken as dead and reconnected: a
  /// server that stalls (hung, or a cable pulled, which TCP alone notices only after
  /// minutes) must not leave the navigation on its last sample. PlusServer streams its
  /// transforms at the tracker's rate, so a few seconds of silence is a failure. 0: wait
  /// for ever.
  int stallTimeoutMs = 3000;
  /// Largest body accepted (bytes); a 4K RGB frame is 25 MB. Bigger claims are taken for
  /// corruption: the connection is dropped rather than gigabytes read or skipped.
  uint64_t maxBodyBytes = 256ull << 20;
  /// After connecting, send a header-version-2 GET_STATUS: PlusServer answers every client in
  /// the highest header version the client has used, so this asks for version 2 (tool status
  /// metadata). Off: the client stays a version-1 client.
  bool requestVersion2 = true;
  /// Messages sent after each (re)connection, e.g. STT_TDATA (in header version 1 or 2 per
  /// requestVersion2).
  std::vector<OutgoingMessage> sendOnConnect;
};

struct ClientStats {
  bool connected = false;
  uint64_t connects = 0, connectFailures = 0, disconnects = 0;
  uint64_t messages = 0; ///< decoded and stored
  uint64_t badCrc = 0, malformed = 0, skippedUnknown = 0;
  uint64_t outOfSync = 0;           ///< headers that could not start a message (connection dropped)
  uint64_t oversized = 0;           ///< bodies above maxBodyBytes (connection dropped)
  uint64_t truncated = 0;           ///< connections cut inside a message
  uint64_t stalls = 0;              ///< connections dropped after stallTimeoutMs without a byte
  double lastReconnectSeconds = -1; ///< from the last drop to the next connection (-1: none yet)
  std::string lastError;
};

class IgtlClient {
public:
  IgtlClient(ClientOptions options, std::shared_ptr<DeviceStore> store);
  ~IgtlClient(); ///< stops the thread
  IgtlClient(const IgtlClient&) = delete;
  IgtlClient& operator=(const IgtlClient&) = delete;

  void start();
  /// Stop and join (returns within about 0.1 s plus a connect in progress).
  void stop();
  ClientStats stats() const;
  const std::shared_ptr<DeviceStore>& store() const { return store_; }
  /// Called on the receiving thread after each stored message (e.g. for recording);
  /// must be quick. Set before start().
  void setObserver(std::function<void(const std::shared_ptr<const DeviceSample>&)> observer) {
    observer_ = std::move(observer);
  }

private:
  void run();
  void session(class TcpSocket& socket);
  template <class F>
  void update(F f);

  ClientOptions options_;
  std::shared_ptr<DeviceStore> store_;
  std::function<void(const std::shared_ptr<const DeviceSample>&)> observer_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
  mutable std::mutex statsMutex_;
  ClientStats stats_;
};

} // namespace mtfn::igtlink
