#include "OpenIGTLink/SampleDecoder.h"

#include "Core/Error.h"

namespace mtfn::igtlink {

bool isDecodedType(const std::string& t) {
  return t == "TRANSFORM" || t == "POSITION" || t == "QTRANS" || t == "IMAGE" || t == "TDATA" || t == "STATUS" ||
         t == "STRING";
}

DeviceSample decodeSample(const MessageHeader& h, const BodyView& body) {
  DeviceSample s;
  s.deviceName = h.deviceName;
  s.type = h.type;
  s.headerVersion = h.version;
  s.senderTime = timestampToSeconds(h.timestamp);
  s.metadata = body.metadata;
  const uint8_t* c = body.content;
  const size_t n = body.contentSize;
  if (h.type == "TRANSFORM") {
    s.transform = decodeTransform(c, n);
  } else if (h.type == "POSITION" || h.type == "QTRANS") {
    s.transform = decodePosition(c, n);
  } else if (h.type == "IMAGE") {
    s.image = std::make_shared<const ImageContent>(decodeImage(c, n));
  } else if (h.type == "TDATA") {
    s.trackingData = decodeTrackingData(c, n);
  } else if (h.type == "STATUS") {
    s.status = decodeStatus(c, n);
  } else if (h.type == "STRING") {
    s.text = decodeString(c, n);
  } else {
    throw InputError("message type '" + h.type + "' is not decoded");
  }
  // Plus's per-tool status travels only as version-2 metadata (TRANSFORM and IMAGE).
  if (const auto it = s.metadata.find("TransformStatus"); it != s.metadata.end()) s.toolStatus = it->second.value;
  return s;
}

} // namespace mtfn::igtlink
