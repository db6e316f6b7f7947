#pragma once
// The 58-byte OpenIGTLink message header (Docs/OpenIGTLink.md), common to header versions
// 1 and 2: version, type name, device name, timestamp, body size, CRC-64 of the body, all
// big-endian. The layout comes from Debian's libOpenIGTLink 1.11 (igtlutil); what it lacks
// (the v2 extended header and metadata) is in MessageFraming.h.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

namespace mtfn::igtlink {

constexpr size_t kHeaderSize = 58;
constexpr size_t kTypeNameSize = 12;
constexpr size_t kDeviceNameSize = 20;

struct MessageHeader {
  uint16_t version = 1;   ///< header version: 1, or 2 (protocol 3: extended header + metadata)
  std::string type;       ///< "TRANSFORM", "IMAGE", ... (at most 12 characters)
  std::string deviceName; ///< "NeedleToTracker", "Image_Reference", ... (at most 20)
  uint64_t timestamp = 0; ///< sender clock, 32.32 fixed point seconds (0 = unused)
  uint64_t bodySize = 0;  ///< bytes after the header
  uint64_t crc = 0;       ///< CRC-64 (ECMA-182) of the body
};

/// Serialise to network byte order. InputError when a name is too long or not ASCII.
std::array<uint8_t, kHeaderSize> encodeHeader(const MessageHeader& header);

/// Parse 58 bytes. Never fails: use headerProblem() to judge the result.
MessageHeader decodeHeader(const uint8_t* bytes);

/// Why 58 bytes cannot be the start of a message (the stream is out of sync), or "" when
/// they can: version 0 or above 0xff, an empty type name or one with non-printable
/// characters, a device name with non-printable characters, bytes after a name's
/// terminating zero. Checked on the raw bytes because decodeHeader() drops the padding.
std::string headerProblem(const uint8_t* bytes);

/// CRC-64 with the ECMA-182 polynomial, as OpenIGTLink computes it (initial value 0, no
/// reflection, no final xor).
uint64_t crc64(const uint8_t* data, size_t size, uint64_t crc = 0);

/// OpenIGTLink timestamps: upper 32 bits whole seconds, lower 32 bits the fraction.
double timestampToSeconds(uint64_t timestamp);
uint64_t timestampFromSeconds(double seconds);

} // namespace mtfn::igtlink
