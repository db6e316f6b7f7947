#pragma once
// What the OpenIGTLink tests share: messages written out byte by byte from the protocol
// specification (Docs/OpenIGTLink.md) with a bitwise CRC-64, independent of the engine's
// encoder and of libOpenIGTLink; a tiny scripted TCP peer on an ephemeral port.
#include "Geometry/RigidTransform.h"

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace mtfn::test {

/// CRC-64/ECMA-182 bit by bit (polynomial 0x42F0E1EBA9EA3693, init 0, no reflection).
uint64_t bitwiseCrc64(const uint8_t* data, size_t n);

/// Big-endian byte writer.
struct Bytes {
  std::vector<uint8_t> v;
  Bytes& u8(uint8_t x);
  Bytes& u16(uint16_t x);
  Bytes& u32(uint32_t x);
  Bytes& u64(uint64_t x);
  Bytes& f32(float x);
  Bytes& fixed(const std::string& s, size_t n); ///< zero-padded to n bytes
  Bytes& raw(const std::string& s);
  Bytes& raw(const std::vector<uint8_t>& b);
};

/// TRANSFORM content: the upper 3x4 of m, column by column, float32.
std::vector<uint8_t> handTransformContent(const Mat4& m);

/// A complete message: 58-byte header (version, type, device, timestamp, body size, CRC)
/// followed by the body; for version 2 the body is the 12-byte extended header, the
/// content, the metadata header and the metadata (keys in the order given).
std::vector<uint8_t> handMessage(uint16_t version, const std::string& type, const std::string& device,
                                 uint64_t timestamp, const std::vector<uint8_t>& content,
                                 const std::vector<std::pair<std::string, std::string>>& metadata = {},
                                 uint32_t messageId = 0);

/// A listening TCP socket on 127.0.0.1 and an ephemeral port (bound to port 0), or a given
/// port (to stand for a restarted server).
class TestListener {
public:
  explicit TestListener(int port = 0);
  ~TestListener();
  int port() const { return port_; }
  /// Accept one connection (-1 after timeoutMs).
  int accept(int timeoutMs);

private:
  int fd_ = -1, port_ = 0;
};
bool sendAll(int fd, const std::vector<uint8_t>& bytes);
void closeFd(int fd);

/// A program run for a test (stdout and stderr to `outputFile`, or discarded), stopped by
/// its PID (SIGTERM, then SIGKILL) when the object goes away.
class ChildProcess {
public:
  explicit ChildProcess(const std::vector<std::string>& argv, const std::string& outputFile = "");
  ~ChildProcess();
  void stop();
  bool running();

private:
  int pid_ = -1;
};

/// Poll `done` every 10 ms for up to `seconds`; true once it holds.
bool waitUntil(const std::function<bool()>& done, double seconds);

/// Whole file as bytes ("" when unreadable).
std::string readFileBytes(const std::string& path);

/// A free TCP port on 127.0.0.1 (bound to port 0, then released) for peers that take a
/// port number on their command line.
int freeLoopbackPort();

} // namespace mtfn::test
