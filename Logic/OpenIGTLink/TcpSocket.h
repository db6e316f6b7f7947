#pragma once
// TCP sockets for the OpenIGTLink client and server (POSIX; loopback or LAN). Every wait
// is bounded and checks a stop flag, so no thread hangs on a silent peer.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <string>

namespace mtfn::igtlink {

enum class IoResult { Ok, Closed, Stopped, TimedOut, Error };

class TcpSocket {
public:
  TcpSocket() = default;
  explicit TcpSocket(int fd) : fd_(fd) {}
  ~TcpSocket();
  TcpSocket(TcpSocket&& o) noexcept : fd_(o.fd_) { o.fd_ = -1; }
  TcpSocket& operator=(TcpSocket&& o) noexcept;
  TcpSocket(const TcpSocket&) = delete;
  TcpSocket& operator=(const TcpSocket&) = delete;

  bool valid() const { return fd_ >= 0; }
  int fd() const { return fd_; }
  void close();

  /// Connect within timeoutMs; an invalid socket and `error` set on failure.
  static TcpSocket connectTo(const std::string& host, int port, int timeoutMs, std::string* error);

  /// Read exactly n bytes; waits in slices of sliceMs and returns Stopped once `stop` is
  /// set, TimedOut when no byte has arrived for idleTimeoutMs (0: no limit). `got` receives
  /// the bytes read (less than n unless Ok).
  IoResult readExact(uint8_t* buffer, size_t n, const std::atomic<bool>& stop, size_t* got = nullptr, int sliceMs = 100,
                     int idleTimeoutMs = 0);
  /// Write all bytes (blocking socket), giving up after timeoutMs without progress.
  IoResult writeAll(const uint8_t* data, size_t n, int timeoutMs);

  /// Non-blocking mode for the server's event loop.
  void setNonBlocking();
  /// Small messages (transforms) leave at once instead of waiting for Nagle's algorithm.
  void setNoDelay();

private:
  int fd_ = -1;
};

/// A listening socket. InputError naming the address when it cannot be bound.
class TcpListener {
public:
  TcpListener() = default;
  TcpListener(const std::string& address, int port); ///< port 0: an ephemeral port
  ~TcpListener();
  TcpListener(TcpListener&& o) noexcept : fd_(o.fd_), port_(o.port_) { o.fd_ = -1; }
  TcpListener& operator=(TcpListener&& o) noexcept;
  int fd() const { return fd_; }
  int port() const { return port_; } ///< the bound port (the ephemeral one when 0 was asked)
  /// Accept one pending connection (invalid when none); `peer` gets "address:port".
  TcpSocket accept(std::string* peer = nullptr);

private:
  int fd_ = -1;
  int port_ = 0;
};

} // namespace mtfn::igtlink
