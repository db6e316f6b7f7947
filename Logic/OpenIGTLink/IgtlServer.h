#pragma once
// A PlusServer-compatible OpenIGTLink server: one event-loop thread accepts clients, reads
// what they send and writes queued messages without blocking, so a slow client never
// delays the others. Like PlusServer it answers each client in the highest header version
// that client has sent (capped at 2): version-1 clients get plain messages, version-2
// clients the extended header and metadata. It answers GET_STATUS with STATUS OK and
// STT_TDATA / STP_TDATA with RTS_TDATA (TDATA then flows to that client only).
// Each client's queue is bounded: when it is full the oldest unsent messages are dropped
// (and counted), so memory stays flat whatever a client does; a client that takes no byte
// for maxClientStallMs while messages wait for it is disconnected (and counted).
#include "OpenIGTLink/MessageFraming.h"

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace mtfn::igtlink {

struct ServerOptions {
  std::string address = "127.0.0.1"; ///< loopback unless asked otherwise
  int port = 18944;                  ///< 0: an ephemeral port (see IgtlServer::port())
  size_t maxQueuedBytesPerClient = 32u << 20;
  int maxClients = 32;
  uint16_t maxHeaderVersion = 2;
  size_t maxClientBodyBytes = 1u << 20; ///< clients only send small requests
  /// A client that has taken no byte for this long while messages wait for it (hung, or
  /// gone without a FIN) is disconnected; a live client that reconnects starts afresh.
  /// 0: never (its queue stays bounded and drops).
  int maxClientStallMs = 10000;
};

/// Who receives a broadcast message.
enum class Audience {
  All,
  Version2Only, ///< e.g. a transform whose status is not OK (v1 cannot say so)
  Version1Only,
  TrackingDataSubscribers ///< clients that sent STT_TDATA
};

struct ServerClientStats {
  int id = 0;
  std::string peer;
  uint16_t headerVersion = 1;
  bool trackingData = false;
  uint64_t sent = 0, dropped = 0, received = 0, badCrc = 0;
  size_t queuedBytes = 0;
};

struct ServerStats {
  uint64_t accepted = 0, disconnected = 0, refused = 0;
  uint64_t stalledClients = 0; ///< disconnected after maxClientStallMs without taking a byte
  uint64_t broadcasts = 0, dropped = 0;
  std::vector<ServerClientStats> clients;
};

class IgtlServer {
public:
  /// Binds at once: InputError naming the address when it cannot listen.
  explicit IgtlServer(ServerOptions options);
  ~IgtlServer();
  IgtlServer(const IgtlServer&) = delete;
  IgtlServer& operator=(const IgtlServer&) = delete;

  int port() const;
  void start();
  void stop();

  /// Queue a message for the clients of `audience`, each in its header version.
  void broadcast(const OutgoingMessage& message, Audience audience = Audience::All);
  size_t clientCount() const;
  ServerStats stats() const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

} // namespace mtfn::igtlink
