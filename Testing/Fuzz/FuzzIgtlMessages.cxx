// OpenIGTLink messages as the client reads them from a socket (OpenIGTLink/IgtlClient): a
// stream of 58-byte headers (MessageHeader) each followed by its body, taken apart by its
// header version (MessageFraming: v1 content, v2 extended header + content + metadata) and
// decoded by type (SampleDecoder, MessageContent: TRANSFORM, POSITION/QTRANS, IMAGE, TDATA,
// STATUS, STRING). The client's limit on the body size is the rest of the input here.
// The CRC is not checked: a peer can compute it, and the decoders must hold anyway; a CRC
// check would only hide the bodies from the fuzzer.
#include "FuzzTarget.h"
#include "OpenIGTLink/MessageFraming.h"
#include "OpenIGTLink/SampleDecoder.h"

#include <cmath>

using namespace mtfn::igtlink;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  size_t at = 0;
  while (size - at >= kHeaderSize) {
    const uint8_t* header = data + at;
    at += kHeaderSize;
    if (!headerProblem(header).empty()) return 0; // out of sync: the client reconnects
    const MessageHeader h = decodeHeader(header);
    mtfn::fuzz::require(h.version >= 1 && h.version <= 0xff && !h.type.empty() && h.type.size() <= kTypeNameSize &&
                            h.deviceName.size() <= kDeviceNameSize,
                        "decodeHeader", "a header that headerProblem accepted");
    if (h.bodySize > size - at) return 0; // the client would wait for the rest
    const uint8_t* body = data + at;
    const size_t n = static_cast<size_t>(h.bodySize);
    at += n;
    (void)crc64(body, n);
    if (!isDecodedType(h.type) || (h.version != 1 && h.version != 2)) continue; // skipped by size
    DeviceSample s;
    if (!mtfn::fuzz::returnsOrInputError("decodeSample", [&] { s = decodeSample(h, splitBody(h.version, body, n)); }))
      continue;
    if (s.transform) mtfn::fuzz::require(s.transform->allFinite(), "decodeSample", "a finite transform");
    if (s.image) {
      const ImageContent& im = *s.image;
      mtfn::fuzz::require(
          im.pixels.cols == im.subvolumeSize[0] && im.pixels.rows == im.subvolumeSize[1] * im.subvolumeSize[2],
          "decodeImage", "pixels of the sub-volume's size");
    }
  }
  return 0;
}
