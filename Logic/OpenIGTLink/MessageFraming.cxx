#include "OpenIGTLink/MessageFraming.h"

#include "Core/Error.h"

#include <cstring>

namespace mtfn::igtlink {

namespace {

uint16_t be16(const uint8_t* p) { return static_cast<uint16_t>((p[0] << 8) | p[1]); }
uint32_t be32(const uint8_t* p) {
  return (uint32_t(p[0]) << 24) | (uint32_t(p[1]) << 16) | (uint32_t(p[2]) << 8) | uint32_t(p[3]);
}
void put16(std::vector<uint8_t>& v, uint16_t x) {
  v.push_back(uint8_t(x >> 8));
  v.push_back(uint8_t(x));
}
void put32(std::vector<uint8_t>& v, uint32_t x) {
  for (int s = 24; s >= 0; s -= 8) v.push_back(uint8_t(x >> s));
}

} // namespace

BodyView splitBody(uint16_t version, const uint8_t* body, size_t size) {
  BodyView v;
  if (version == 1) {
    v.content = body;
    v.contentSize = size;
    return v;
  }
  if (version != 2) throw InputError("header version " + std::to_string(version) + " is not supported (1 and 2 are)");
  if (size < kExtendedHeaderSize)
    throw InputError("version-2 body of " + std::to_string(size) +
                     " bytes is shorter than the 12-byte extended header");
  const size_t extSize = be16(body);
  const size_t metaHeaderSize = be16(body + 2);
  const size_t metaSize = be32(body + 4);
  v.messageId = be32(body + 8);
  if (extSize < kExtendedHeaderSize || extSize > size)
    throw InputError("EXT_HEADER_SIZE " + std::to_string(extSize) + " is below 12 or beyond the body (" +
                     std::to_string(size) + " bytes)");
  if (extSize + metaHeaderSize + metaSize > size)
    throw InputError("extended header (" + std::to_string(extSize) + ") + METADATA_HEADER_SIZE (" +
                     std::to_string(metaHeaderSize) + ") + METADATA_SIZE (" + std::to_string(metaSize) +
                     ") exceed the body size " + std::to_string(size));
  v.content = body + extSize;
  v.contentSize = size - extSize - metaHeaderSize - metaSize;
  if (metaHeaderSize == 0) {
    if (metaSize != 0) throw InputError("METADATA_SIZE " + std::to_string(metaSize) + " without a metadata header");
    return v;
  }
  const uint8_t* mh = body + size - metaHeaderSize - metaSize;
  const uint8_t* md = body + size - metaSize;
  if (metaHeaderSize < 2) throw InputError("METADATA_HEADER_SIZE 1 cannot hold INDEX_COUNT");
  const size_t count = be16(mh);
  if (metaHeaderSize != 2 + 8 * count)
    throw InputError("METADATA_HEADER_SIZE " + std::to_string(metaHeaderSize) + " does not match INDEX_COUNT " +
                     std::to_string(count) + " (expected " + std::to_string(2 + 8 * count) + ")");
  size_t offset = 0;
  for (size_t i = 0; i < count; ++i) {
    const uint8_t* e = mh + 2 + 8 * i;
    const size_t keySize = be16(e), valueSize = be32(e + 4);
    const uint16_t encoding = be16(e + 2);
    if (offset + keySize + valueSize > metaSize)
      throw InputError("metadata entry " + std::to_string(i) + " (key " + std::to_string(keySize) + " + value " +
                       std::to_string(valueSize) + " bytes) runs past METADATA_SIZE " + std::to_string(metaSize));
    std::string key(reinterpret_cast<const char*>(md + offset), keySize);
    offset += keySize;
    MetadataValue value{encoding, std::string(reinterpret_cast<const char*>(md + offset), valueSize)};
    offset += valueSize;
    v.metadata[key] = std::move(value);
  }
  if (offset != metaSize)
    throw InputError("metadata entries hold " + std::to_string(offset) + " bytes but METADATA_SIZE says " +
                     std::to_string(metaSize));
  return v;
}

std::vector<uint8_t> encodeMessage(const OutgoingMessage& m, uint16_t version) {
  if (version != 1 && version != 2)
    throw InputError("cannot encode OpenIGTLink header version " + std::to_string(version));
  std::vector<uint8_t> out(kHeaderSize);
  if (version == 2) {
    std::vector<uint8_t> metaHeader, metaData;
    if (m.metadata.size() > 0xffff) throw InputError("more than 65535 metadata entries");
    put16(metaHeader, static_cast<uint16_t>(m.metadata.size()));
    for (const auto& [key, value] : m.metadata) {
      if (key.size() > 0xffff) throw InputError("metadata key longer than 65535 bytes");
      put16(metaHeader, static_cast<uint16_t>(key.size()));
      put16(metaHeader, value.encoding);
      put32(metaHeader, static_cast<uint32_t>(value.value.size()));
      metaData.insert(metaData.end(), key.begin(), key.end());
      metaData.insert(metaData.end(), value.value.begin(), value.value.end());
    }
    out.reserve(kHeaderSize + kExtendedHeaderSize + m.content.size() + metaHeader.size() + metaData.size());
    put16(out, kExtendedHeaderSize);
    put16(out, static_cast<uint16_t>(metaHeader.size()));
    put32(out, static_cast<uint32_t>(metaData.size()));
    put32(out, m.messageId);
    out.insert(out.end(), m.content.begin(), m.content.end());
    out.insert(out.end(), metaHeader.begin(), metaHeader.end());
    out.insert(out.end(), metaData.begin(), metaData.end());
  } else {
    out.reserve(kHeaderSize + m.content.size());
    out.insert(out.end(), m.content.begin(), m.content.end());
  }
  MessageHeader h;
  h.version = version;
  h.type = m.type;
  h.deviceName = m.deviceName;
  h.timestamp = m.timestamp;
  h.bodySize = out.size() - kHeaderSize;
  h.crc = crc64(out.data() + kHeaderSize, out.size() - kHeaderSize);
  const auto hb = encodeHeader(h);
  std::memcpy(out.data(), hb.data(), kHeaderSize);
  return out;
}

} // namespace mtfn::igtlink
