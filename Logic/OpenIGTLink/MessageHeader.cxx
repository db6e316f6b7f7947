#include "OpenIGTLink/MessageHeader.h"

#include "Core/Error.h"

#include <igtl_header.h>
#include <igtl_util.h>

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
    if (s[len] < 0x20 || s[len] > 0x7e) return std::string(what) + " has a non-printable byte at offset " + std::to_string(len);
    ++len;
  }
  if (len == 0 && !mayBeEmpty) return std::string(what) + " is empty";
  for (size_t i = len; i < n; ++i)
    if (s[i] != 0) return std::string(what) + " has bytes after its terminating zero";
  return {};
}

void copyName(char* dst, const std::string& s, size_t n, const char* what) {
  if (s.size() > n) throw InputError(std::string("OpenIGTLink ") + what + " '" + s + "' is longer than " + std::to_string(n) + " characters");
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
  if (version == 0 || version > 0xff) return "header version " + std::to_string(version) + " is not a plausible version";
  std::string p = nameProblem(bytes + 2, kTypeNameSize, false, "type name");
  if (p.empty()) p = nameProblem(bytes + 2 + kTypeNameSize, kDeviceNameSize, true, "device name");
  return p;
}

uint64_t crc64(const uint8_t* data, size_t size, uint64_t crc) {
  // libOpenIGTLink's table-driven ECMA-182 CRC; its pointer is not const-correct.
  return ::crc64(const_cast<unsigned char*>(data), static_cast<igtl_uint64>(size), crc);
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
