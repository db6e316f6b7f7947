#include "OpenIGTLink/TcpSocket.h"

#include "Core/Error.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>

namespace mtfn::igtlink {

TcpSocket::~TcpSocket() { close(); }

TcpSocket& TcpSocket::operator=(TcpSocket&& o) noexcept {
  if (this != &o) {
    close();
    fd_ = o.fd_;
    o.fd_ = -1;
  }
  return *this;
}

void TcpSocket::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

TcpSocket TcpSocket::connectTo(const std::string& host, int port, int timeoutMs, std::string* error) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* res = nullptr;
  const std::string service = std::to_string(port);
  if (const int rc = ::getaddrinfo(host.c_str(), service.c_str(), &hints, &res); rc != 0) {
    if (error) *error = "cannot resolve host '" + host + "': " + gai_strerror(rc);
    return {};
  }
  std::string last = "no address for '" + host + "'";
  for (addrinfo* a = res; a; a = a->ai_next) {
    TcpSocket s(::socket(a->ai_family, a->ai_socktype | SOCK_CLOEXEC, a->ai_protocol));
    if (!s.valid()) continue;
    const int flags = ::fcntl(s.fd(), F_GETFL, 0);
    ::fcntl(s.fd(), F_SETFL, flags | O_NONBLOCK);
    int rc = ::connect(s.fd(), a->ai_addr, a->ai_addrlen);
    if (rc != 0 && errno == EINPROGRESS) {
      pollfd p{s.fd(), POLLOUT, 0};
      const int ready = ::poll(&p, 1, timeoutMs);
      int err = ETIMEDOUT;
      if (ready == 1) {
        socklen_t len = sizeof err;
        ::getsockopt(s.fd(), SOL_SOCKET, SO_ERROR, &err, &len);
      } else if (ready < 0) {
        err = errno;
      }
      rc = err == 0 ? 0 : -1;
      errno = err;
    }
    if (rc == 0) {
      ::fcntl(s.fd(), F_SETFL, flags);
      s.setNoDelay();
      ::freeaddrinfo(res);
      return s;
    }
    last = std::string("cannot connect to ") + host + ":" + service + ": " + std::strerror(errno);
  }
  ::freeaddrinfo(res);
  if (error) *error = last;
  return {};
}

IoResult TcpSocket::readExact(uint8_t* buffer, size_t n, const std::atomic<bool>& stop, size_t* got, int sliceMs,
                              int idleTimeoutMs) {
  size_t off = 0;
  auto done = [&](IoResult r) {
    if (got) *got = off;
    return r;
  };
  auto lastByte = std::chrono::steady_clock::now();
  while (off < n) {
    if (stop.load(std::memory_order_relaxed)) return done(IoResult::Stopped);
    pollfd p{fd_, POLLIN, 0};
    const int rc = ::poll(&p, 1, sliceMs);
    if (rc < 0) {
      if (errno == EINTR) continue;
      return done(IoResult::Error);
    }
    if (rc == 0) {
      if (idleTimeoutMs > 0 && std::chrono::steady_clock::now() - lastByte >= std::chrono::milliseconds(idleTimeoutMs))
        return done(IoResult::TimedOut);
      continue;
    }
    const ssize_t r = ::recv(fd_, buffer + off, n - off, 0);
    if (r == 0) return done(IoResult::Closed);
    if (r < 0) {
      if (errno == EINTR || errno == EAGAIN || errno == EWOULDBLOCK) continue;
      return done(errno == ECONNRESET ? IoResult::Closed : IoResult::Error);
    }
    off += size_t(r);
    lastByte = std::chrono::steady_clock::now();
  }
  return done(IoResult::Ok);
}

IoResult TcpSocket::writeAll(const uint8_t* data, size_t n, int timeoutMs) {
  size_t off = 0;
  while (off < n) {
    pollfd p{fd_, POLLOUT, 0};
    const int rc = ::poll(&p, 1, timeoutMs);
    if (rc < 0 && errno == EINTR) continue;
    if (rc <= 0) return IoResult::Error;
    const ssize_t w = ::send(fd_, data + off, n - off, MSG_NOSIGNAL);
    if (w < 0) {
      if (errno == EINTR || errno == EAGAIN || errno == EWOULDBLOCK) continue;
      return errno == EPIPE || errno == ECONNRESET ? IoResult::Closed : IoResult::Error;
    }
    off += size_t(w);
  }
  return IoResult::Ok;
}

void TcpSocket::setNonBlocking() {
  const int flags = ::fcntl(fd_, F_GETFL, 0);
  ::fcntl(fd_, F_SETFL, flags | O_NONBLOCK);
}

void TcpSocket::setNoDelay() {
  int one = 1;
  ::setsockopt(fd_, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
}

TcpListener::TcpListener(const std::string& address, int port) {
  if (port < 0 || port > 65535) throw InputError("port " + std::to_string(port) + " is outside 0..65535");
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
  addrinfo* res = nullptr;
  const std::string service = std::to_string(port);
  if (const int rc = ::getaddrinfo(address.c_str(), service.c_str(), &hints, &res); rc != 0)
    throw InputError("cannot listen on address '" + address + "': " + gai_strerror(rc));
  std::string last;
  for (addrinfo* a = res; a && fd_ < 0; a = a->ai_next) {
    const int fd = ::socket(a->ai_family, a->ai_socktype | SOCK_CLOEXEC, a->ai_protocol);
    if (fd < 0) continue;
    int one = 1;
    ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    if (::bind(fd, a->ai_addr, a->ai_addrlen) == 0 && ::listen(fd, 16) == 0) {
      fd_ = fd;
      sockaddr_storage ss{};
      socklen_t len = sizeof ss;
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&ss), &len);
      port_ = ss.ss_family == AF_INET6 ? ntohs(reinterpret_cast<sockaddr_in6*>(&ss)->sin6_port)
                                       : ntohs(reinterpret_cast<sockaddr_in*>(&ss)->sin_port);
    } else {
      last = std::strerror(errno);
      ::close(fd);
    }
  }
  ::freeaddrinfo(res);
  if (fd_ < 0) throw InputError("cannot listen on " + address + ":" + service + ": " + last);
  const int flags = ::fcntl(fd_, F_GETFL, 0);
  ::fcntl(fd_, F_SETFL, flags | O_NONBLOCK);
}

TcpListener::~TcpListener() {
  if (fd_ >= 0) ::close(fd_);
}

TcpListener& TcpListener::operator=(TcpListener&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = o.fd_;
    port_ = o.port_;
    o.fd_ = -1;
  }
  return *this;
}

TcpSocket TcpListener::accept(std::string* peer) {
  sockaddr_storage ss{};
  socklen_t len = sizeof ss;
  const int fd = ::accept4(fd_, reinterpret_cast<sockaddr*>(&ss), &len, SOCK_CLOEXEC);
  if (fd < 0) return {};
  if (peer) {
    char host[INET6_ADDRSTRLEN] = "?";
    int p = 0;
    if (ss.ss_family == AF_INET) {
      auto* a = reinterpret_cast<sockaddr_in*>(&ss);
      ::inet_ntop(AF_INET, &a->sin_addr, host, sizeof host);
      p = ntohs(a->sin_port);
    } else if (ss.ss_family == AF_INET6) {
      auto* a = reinterpret_cast<sockaddr_in6*>(&ss);
      ::inet_ntop(AF_INET6, &a->sin6_addr, host, sizeof host);
      p = ntohs(a->sin6_port);
    }
    *peer = std::string(host) + ":" + std::to_string(p);
  }
  return TcpSocket(fd);
}

} // namespace mtfn::igtlink
