#include "OpenIGTLink/MessageHeader.h"

#include "Core/Error.h"

#include <igtl_header.h>

#include <cmath>
#include <cstring>

namespace mtfn::igtlink {

namespace {

std::string fixedString(const char* s, size_t n) {
  size_t len = 0;
  while (len < n && s[len] != '\0') ++len;
  return std::string(s, len);
}

/// A printable ASCII name of at most n characters, zero-padded to n bytes.
std::string nameProblem(const uint8_t* s, size_t n, bool mayBeEmpty, const char* what) {
  size_t len = 0;
  while (len < n && s[len] != 0) {
    if (s[len] < 0x20 || s[len] > 0x7e)
      return std::string(what) + " has a non-printable byte at offset " + std::to_string(len);
    ++len;
  }
  if (len == 0 && !mayBeEmpty) return std::string(what) + " is empty";
  for (size_t i = len; i < n; ++i)
    if (s[i] != 0) return std::string(what) + " has bytes after its terminating zero";
  return {};
}

void copyName(char* dst, const std::string& s, size_t n, const char* what) {
  if (s.size() > n)
    throw InputError(std::string("OpenIGTLink ") + what + " '" + s + "' is longer than " + std::to_string(n) +
                     " characters");
  for (char c : s)
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) > 0x7e)
      throw InputError(std::string("OpenIGTLink ") + what + " '" + s + "' has a non-printable character");
  std::memset(dst, 0, n);
  std::memcpy(dst, s.data(), s.size());
}

} // namespace

std::array<uint8_t, kHeaderSize> encodeHeader(const MessageHeader& h) {
  static_assert(sizeof(igtl_header) == kHeaderSize, "libOpenIGTLink's header layout");
  igtl_header raw;
  raw.version = h.version;
  copyName(raw.name, h.type, kTypeNameSize, "type name");
  copyName(raw.device_name, h.deviceName, kDeviceNameSize, "device name");
  raw.timestamp = h.timestamp;
  raw.body_size = h.bodySize;
  raw.crc = h.crc;
  igtl_header_convert_byte_order(&raw);
  std::array<uint8_t, kHeaderSize> out;
  std::memcpy(out.data(), &raw, kHeaderSize);
  return out;
}

MessageHeader decodeHeader(const uint8_t* bytes) {
  igtl_header raw;
  std::memcpy(&raw, bytes, kHeaderSize);
  igtl_header_convert_byte_order(&raw);
  MessageHeader h;
  h.version = raw.version;
  h.type = fixedString(raw.name, kTypeNameSize);
  h.deviceName = fixedString(raw.device_name, kDeviceNameSize);
  h.timestamp = raw.timestamp;
  h.bodySize = raw.body_size;
  h.crc = raw.crc;
  return h;
}

std::string headerProblem(const uint8_t* bytes) {
  const unsigned version = (unsigned(bytes[0]) << 8) | bytes[1];
  if (version == 0 || version > 0xff)
    return "header version " + std::to_string(version) + " is not a plausible version";
  std::string p = nameProblem(bytes + 2, kTypeNameSize, false, "type name");
  if (p.empty()) p = nameProblem(bytes + 2 + kTypeNameSize, kDeviceNameSize, true, "device name");
  return p;
}

// Written here rather than taken from libOpenIGTLink: its byte-at-a-time CRC costs a few ms
// per megapixel frame (10 ms on a loaded 2-core machine), most of the navigation loop's 5 ms
// latency budget. Slicing by 8 (eight tables, one 64-bit word per step) is several times
// faster and gives the same ECMA-182 CRC (tested against libOpenIGTLink's and a bitwise one).
namespace {
constexpr uint64_t kCrc64Polynomial = 0x42F0E1EBA9EA3693ULL;
struct Crc64Tables {
  uint64_t t[8][256];
  Crc64Tables() {
    for (int b = 0; b < 256; ++b) {
      uint64_t c = uint64_t(b) << 56;
      for (int i = 0; i < 8; ++i) c = (c & 0x8000000000000000ULL) ? (c << 1) ^ kCrc64Polynomial : c << 1;
      t[0][b] = c;
    }
    for (int k = 1; k < 8; ++k)
      for (int b = 0; b < 256; ++b) t[k][b] = (t[k - 1][b] << 8) ^ t[0][t[k - 1][b] >> 56];
  }
};
} // namespace

uint64_t crc64(const uint8_t* data, size_t size, uint64_t crc) {
  static const Crc64Tables tables;
  const auto& t = tables.t;
  while (size >= 8) {
    uint64_t w = 0;
    for (int i = 0; i < 8; ++i) w = (w << 8) | data[i];
    const uint64_t x = crc ^ w;
    crc = t[7][x >> 56] ^ t[6][(x >> 48) & 0xff] ^ t[5][(x >> 40) & 0xff] ^ t[4][(x >> 32) & 0xff] ^
          t[3][(x >> 24) & 0xff] ^ t[2][(x >> 16) & 0xff] ^ t[1][(x >> 8) & 0xff] ^ t[0][x & 0xff];
    data += 8;
    size -= 8;
  }
  while (size-- > 0) crc = t[0][(crc >> 56) ^ *data++] ^ (crc << 8);
  return crc;
}

double timestampToSeconds(uint64_t t) {
  return static_cast<double>(t >> 32) + static_cast<double>(t & 0xffffffffu) / 4294967296.0;
}

uint64_t timestampFromSeconds(double seconds) {
  if (!(seconds > 0) || !std::isfinite(seconds)) return 0;
  double whole = std::floor(seconds);
  double frac = std::round((seconds - whole) * 4294967296.0);
  if (frac >= 4294967296.0) {
    whole += 1;
    frac = 0;
  }
  if (whole >= 4294967296.0) return 0;
  return (static_cast<uint64_t>(whole) << 32) | static_cast<uint64_t>(frac);
}

} // namespace mtfn::igtlink
