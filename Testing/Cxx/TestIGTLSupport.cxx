#include "TestIGTLSupport.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <chrono>
#include <csignal>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace mtfn::test {

uint64_t bitwiseCrc64(const uint8_t* data, size_t n) {
  const uint64_t poly = 0x42F0E1EBA9EA3693ULL;
  uint64_t crc = 0;
  for (size_t i = 0; i < n; ++i) {
    crc ^= uint64_t(data[i]) << 56;
    for (int b = 0; b < 8; ++b) crc = (crc & 0x8000000000000000ULL) ? (crc << 1) ^ poly : crc << 1;
  }
  return crc;
}

Bytes& Bytes::u8(uint8_t x) {
  v.push_back(x);
  return *this;
}
Bytes& Bytes::u16(uint16_t x) { return u8(uint8_t(x >> 8)).u8(uint8_t(x)); }
Bytes& Bytes::u32(uint32_t x) { return u16(uint16_t(x >> 16)).u16(uint16_t(x)); }
Bytes& Bytes::u64(uint64_t x) { return u32(uint32_t(x >> 32)).u32(uint32_t(x)); }
Bytes& Bytes::f32(float x) {
  uint32_t u;
  std::memcpy(&u, &x, 4);
  return u32(u);
}
Bytes& Bytes::fixed(const std::string& s, size_t n) {
  for (size_t i = 0; i < n; ++i) v.push_back(i < s.size() ? uint8_t(s[i]) : 0);
  return *this;
}
Bytes& Bytes::raw(const std::string& s) {
  v.insert(v.end(), s.begin(), s.end());
  return *this;
}
Bytes& Bytes::raw(const std::vector<uint8_t>& b) {
  v.insert(v.end(), b.begin(), b.end());
  return *this;
}

std::vector<uint8_t> handTransformContent(const Mat4& m) {
  Bytes b;
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 3; ++r) b.f32(static_cast<float>(m(r, c)));
  return b.v;
}

std::vector<uint8_t> handMessage(uint16_t version, const std::string& type, const std::string& device,
                                 uint64_t timestamp, const std::vector<uint8_t>& content,
                                 const std::vector<std::pair<std::string, std::string>>& metadata, uint32_t messageId) {
  Bytes body;
  if (version >= 2) {
    Bytes mh, md;
    mh.u16(static_cast<uint16_t>(metadata.size()));
    for (const auto& [k, val] : metadata) {
      mh.u16(static_cast<uint16_t>(k.size())).u16(3).u32(static_cast<uint32_t>(val.size()));
      md.raw(k).raw(val);
    }
    body.u16(12).u16(static_cast<uint16_t>(mh.v.size())).u32(static_cast<uint32_t>(md.v.size())).u32(messageId);
    body.raw(content).raw(mh.v).raw(md.v);
  } else {
    body.raw(content);
  }
  Bytes msg;
  msg.u16(version).fixed(type, 12).fixed(device, 20).u64(timestamp).u64(body.v.size());
  msg.u64(bitwiseCrc64(body.v.data(), body.v.size()));
  msg.raw(body.v);
  return msg.v;
}

TestListener::TestListener(int port) {
  fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
  int one = 1;
  ::setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(static_cast<uint16_t>(port));
  if (::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 || ::listen(fd_, 8) != 0)
    throw std::runtime_error("test listener: cannot bind 127.0.0.1:0");
  socklen_t len = sizeof a;
  ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len);
  port_ = ntohs(a.sin_port);
}

TestListener::~TestListener() { closeFd(fd_); }

int TestListener::accept(int timeoutMs) {
  pollfd p{fd_, POLLIN, 0};
  if (::poll(&p, 1, timeoutMs) <= 0) return -1;
  return ::accept(fd_, nullptr, nullptr);
}

bool sendAll(int fd, const std::vector<uint8_t>& bytes) {
  size_t off = 0;
  while (off < bytes.size()) {
    const ssize_t n = ::send(fd, bytes.data() + off, bytes.size() - off, MSG_NOSIGNAL);
    if (n <= 0) return false;
    off += size_t(n);
  }
  return true;
}

void closeFd(int fd) {
  if (fd >= 0) ::close(fd);
}

ChildProcess::ChildProcess(const std::vector<std::string>& argv, const std::string& outputFile) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  const std::string out = outputFile.empty() ? "/dev/null" : outputFile;
  posix_spawn_file_actions_addopen(&actions, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) throw std::runtime_error("cannot start " + argv[0]);
  pid_ = pid;
}

ChildProcess::~ChildProcess() { stop(); }

bool ChildProcess::running() {
  if (pid_ <= 0) return false;
  int status = 0;
  if (::waitpid(pid_, &status, WNOHANG) == pid_) {
    pid_ = -1;
    return false;
  }
  return true;
}

void ChildProcess::stop() {
  if (pid_ <= 0) return;
  ::kill(pid_, SIGTERM);
  for (int i = 0; i < 100; ++i) {
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      return;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ::kill(pid_, SIGKILL);
  int status = 0;
  ::waitpid(pid_, &status, 0);
  pid_ = -1;
}

bool waitUntil(const std::function<bool()>& done, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return done();
}

std::string readFileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

int freeLoopbackPort() {
  TestListener l;
  return l.port();
}

} // namespace mtfn::test
