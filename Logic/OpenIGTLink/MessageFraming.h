#pragma once
// Whole OpenIGTLink messages: header + body, where a header-version-2 body is
//   extended header (12 bytes: EXT_HEADER_SIZE u16, METADATA_HEADER_SIZE u16,
//   METADATA_SIZE u32, MESSAGE_ID u32) | content | metadata header (INDEX_COUNT u16,
//   then per entry KEY_SIZE u16, VALUE_ENCODING u16, VALUE_SIZE u32) | keys and values
// (Docs/OpenIGTLink.md). Written by hand: Debian's libOpenIGTLink 1.11 predates header
// version 2 and cannot build or parse it. The content has the same layout in both versions.
#include "OpenIGTLink/MessageHeader.h"

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace mtfn::igtlink {

constexpr size_t kExtendedHeaderSize = 12;
/// IANA MIBenum of US-ASCII, the encoding Plus uses for its metadata values.
constexpr uint16_t kEncodingUsAscii = 3;

struct MetadataValue {
  uint16_t encoding = kEncodingUsAscii;
  std::string value; ///< the bytes as sent
};
using Metadata = std::map<std::string, MetadataValue>;

/// A received body taken apart (content points into the caller's buffer).
struct BodyView {
  const uint8_t* content = nullptr;
  size_t contentSize = 0;
  Metadata metadata;      ///< empty for version 1
  uint32_t messageId = 0; ///< version 2 only
};

/// Take a body apart by its header version: version 1 is all content; version 2 is
/// checked field by field (extended header size at least 12 and within the body, metadata
/// sizes within the body, every key and value inside the metadata block, the entries
/// adding up to METADATA_SIZE). InputError naming the field when something does not fit.
/// Other versions: InputError (the caller skips such a message by its body size).
BodyView splitBody(uint16_t version, const uint8_t* body, size_t size);

/// A message to send, independent of the header version it will be sent in.
struct OutgoingMessage {
  std::string type, deviceName;
  uint64_t timestamp = 0;
  std::vector<uint8_t> content;
  Metadata metadata; ///< sent only in version 2
  uint32_t messageId = 0;
};

/// Header + body in `version` (1 or 2), CRC computed over the whole body.
std::vector<uint8_t> encodeMessage(const OutgoingMessage& message, uint16_t version);

} // namespace mtfn::igtlink
