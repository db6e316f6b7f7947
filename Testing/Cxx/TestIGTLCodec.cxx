// OpenIGTLink codec: header, v2 framing with metadata, CRC-64, message contents. Oracles:
// bytes written out by hand from the protocol specification (TestIGTLSupport.h), the
// CRC-64 check value, and Debian's libOpenIGTLink 1.11 classes as an independent
// implementation of the version-1 contents.
#include "TestIGTLSupport.h"

#include "Core/Error.h"
#include "OpenIGTLink/MessageContent.h"
#include "OpenIGTLink/MessageFraming.h"
#include "OpenIGTLink/MessageHeader.h"

#include <igtlImageMessage.h>
#include <igtlMessageHeader.h>
#include <igtlStatusMessage.h>
#include <igtlStringMessage.h>
#include <igtlTrackingDataMessage.h>
#include <igtlTransformMessage.h>
#include <igtl_util.h>

#include <gtest/gtest.h>

#include <cstring>
#include <random>

using namespace mtfn;
using namespace mtfn::igtlink;
using mtfn::test::Bytes;

namespace {

Mat4 sampleTransform() { return makeRigid(rotationFromEulerXYZ(Vec3(0.3, -0.7, 1.1)), Vec3(12.5, -40.25, 301.0)); }

struct Parsed {
  MessageHeader header;
  BodyView body;
};
// Parsed points into the message: a temporary would leave it dangling (ASan found one).
Parsed parse(std::vector<uint8_t>&& msg) = delete;
Parsed parse(const std::vector<uint8_t>& msg) {
  EXPECT_GE(msg.size(), kHeaderSize);
  EXPECT_EQ(headerProblem(msg.data()), "");
  Parsed p{decodeHeader(msg.data()), {}};
  EXPECT_EQ(p.header.bodySize, msg.size() - kHeaderSize);
  p.body = splitBody(p.header.version, msg.data() + kHeaderSize, msg.size() - kHeaderSize);
  return p;
}

} // namespace

TEST(IGTLCodec, Crc64MatchesTheEcma182CheckValueABitwiseImplementationAndLibOpenIGTLink) {
  const std::string check = "123456789";
  // CRC-64/ECMA-182 (no reflection, init 0, no final xor) of "123456789".
  EXPECT_EQ(crc64(reinterpret_cast<const uint8_t*>(check.data()), check.size()), 0x6C40DF5F0B497347ULL);
  EXPECT_EQ(test::bitwiseCrc64(reinterpret_cast<const uint8_t*>(check.data()), check.size()), 0x6C40DF5F0B497347ULL);
  std::mt19937 rng(7);
  for (size_t n : {0, 1, 7, 8, 9, 1000, 65537}) {
    std::vector<uint8_t> b(n);
    for (auto& x : b) x = uint8_t(rng());
    EXPECT_EQ(crc64(b.data(), n), test::bitwiseCrc64(b.data(), n)) << n << " bytes";
    EXPECT_EQ(crc64(b.data(), n), ::crc64(b.data(), n, 0)) << n << " bytes, libOpenIGTLink";
    if (n >= 5) {
      EXPECT_EQ(igtlink::crc64(b.data() + 5, n - 5, igtlink::crc64(b.data(), 5)), igtlink::crc64(b.data(), n))
          << "continued over two pieces";
    }
  }
}

TEST(IGTLCodec, TimestampsAre32Dot32FixedPoint) {
  EXPECT_EQ(timestampFromSeconds(1.5), (uint64_t(1) << 32) | 0x80000000u);
  EXPECT_DOUBLE_EQ(timestampToSeconds((uint64_t(280) << 32) | 0x40000000u), 280.25);
  EXPECT_NEAR(timestampToSeconds(timestampFromSeconds(1734510000.123456)), 1734510000.123456, 1e-6);
  EXPECT_EQ(timestampFromSeconds(-1), 0u);
}

TEST(IGTLCodec, HandBuiltVersion1TransformParsesAndOurEncoderReproducesItByteForByte) {
  const Mat4 T = sampleTransform();
  const uint64_t ts = (uint64_t(1000) << 32) | 0x20000000u;
  const auto msg = test::handMessage(1, "TRANSFORM", "NeedleToTracker", ts, test::handTransformContent(T));
  ASSERT_EQ(msg.size(), 58u + 48u);
  // The header fields at the offsets the specification gives.
  EXPECT_EQ(msg[0], 0);
  EXPECT_EQ(msg[1], 1);
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(&msg[2])), "TRANSFORM");
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(&msg[14])), "NeedleToTracker");
  const Parsed p = parse(msg);
  EXPECT_EQ(p.header.version, 1);
  EXPECT_EQ(p.header.type, "TRANSFORM");
  EXPECT_EQ(p.header.deviceName, "NeedleToTracker");
  EXPECT_EQ(p.header.timestamp, ts);
  EXPECT_EQ(p.header.crc, crc64(msg.data() + 58, 48));
  EXPECT_TRUE(p.body.metadata.empty());
  const Mat4 got = decodeTransform(p.body.content, p.body.contentSize);
  EXPECT_LT((got - T).cwiseAbs().maxCoeff(), 1e-4);

  OutgoingMessage out{"TRANSFORM", "NeedleToTracker", ts, encodeTransform(T), {}, 0};
  EXPECT_EQ(encodeMessage(out, 1), msg);
}

TEST(IGTLCodec, HandBuiltVersion2TransformWithTransformStatusMetadata) {
  const Mat4 T = sampleTransform();
  const auto content = test::handTransformContent(T);
  const auto msg =
      test::handMessage(2, "TRANSFORM", "StylusToTracker", 77, content, {{"TransformStatus", "INVALID"}}, 42);
  // body = 12 (extended header) + 48 (content) + 2 + 8 (metadata header) + 15 + 7 (key, value)
  ASSERT_EQ(msg.size(), 58u + 12u + 48u + 10u + 22u);
  EXPECT_EQ(msg[58], 0);
  EXPECT_EQ(msg[59], 12); // EXT_HEADER_SIZE
  EXPECT_EQ(msg[61], 10); // METADATA_HEADER_SIZE
  EXPECT_EQ(msg[65], 22); // METADATA_SIZE
  EXPECT_EQ(msg[69], 42); // MESSAGE_ID
  const Parsed p = parse(msg);
  EXPECT_EQ(p.header.version, 2);
  EXPECT_EQ(p.body.messageId, 42u);
  ASSERT_EQ(p.body.contentSize, 48u);
  EXPECT_EQ(std::memcmp(p.body.content, content.data(), 48), 0);
  ASSERT_EQ(p.body.metadata.count("TransformStatus"), 1u);
  EXPECT_EQ(p.body.metadata.at("TransformStatus").value, "INVALID");
  EXPECT_EQ(p.body.metadata.at("TransformStatus").encoding, kEncodingUsAscii);
  EXPECT_LT((decodeTransform(p.body.content, p.body.contentSize) - T).cwiseAbs().maxCoeff(), 1e-4);

  OutgoingMessage out{"TRANSFORM", "StylusToTracker", 77, encodeTransform(T), {{"TransformStatus", {3, "INVALID"}}},
                      42};
  EXPECT_EQ(encodeMessage(out, 2), msg);
  // The same message in version 1 drops the metadata and the extended header.
  EXPECT_EQ(encodeMessage(out, 1), test::handMessage(1, "TRANSFORM", "StylusToTracker", 77, content));
}

TEST(IGTLCodec, Version2WithSeveralMetadataEntriesAndNoMetadata) {
  const std::vector<uint8_t> content = {1, 2, 3};
  const auto msg = test::handMessage(2, "MYTYPE", "Dev", 0, content, {{"a", "1"}, {"Key2", "value two"}, {"e", ""}});
  const Parsed p = parse(msg);
  EXPECT_EQ(p.body.contentSize, 3u);
  EXPECT_EQ(p.body.metadata.size(), 3u);
  EXPECT_EQ(p.body.metadata.at("Key2").value, "value two");
  EXPECT_EQ(p.body.metadata.at("e").value, "");
  const auto bare = test::handMessage(2, "MYTYPE", "Dev", 0, content);
  const Parsed q = parse(bare);
  EXPECT_EQ(q.body.contentSize, 3u);
  EXPECT_TRUE(q.body.metadata.empty());
}

TEST(IGTLCodec, MalformedVersion2BodiesNameTheField) {
  auto body = [](const std::vector<uint8_t>& msg) { return std::vector<uint8_t>(msg.begin() + 58, msg.end()); };
  auto expectError = [](const std::vector<uint8_t>& b, const std::string& what) {
    try {
      splitBody(2, b.data(), b.size());
      ADD_FAILURE() << "no error for " << what;
    } catch (const InputError& e) { EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what(); }
  };
  const auto good =
      body(test::handMessage(2, "TRANSFORM", "X", 0, test::handTransformContent(Mat4::Identity()), {{"k", "v"}}));
  expectError(std::vector<uint8_t>(good.begin(), good.begin() + 11), "extended header");
  auto b = good;
  b[1] = 8; // EXT_HEADER_SIZE 8
  expectError(b, "EXT_HEADER_SIZE");
  b = good;
  b[7] = 200; // METADATA_SIZE beyond the body
  expectError(b, "exceed the body size");
  b = good;
  b[3] = 12; // METADATA_HEADER_SIZE inconsistent with INDEX_COUNT
  b[7] = 0;
  expectError(b, "INDEX_COUNT");
  b = good;
  b[b.size() - 2 - 8 + 1] = 9; // KEY_SIZE of entry 0 runs past the metadata
  expectError(b, "runs past METADATA_SIZE");
  EXPECT_THROW(splitBody(3, good.data(), good.size()), InputError);
}

TEST(IGTLCodec, HeaderProblemsDetectAStreamOutOfSync) {
  auto msg = test::handMessage(1, "TRANSFORM", "Tool", 0, test::handTransformContent(Mat4::Identity()));
  EXPECT_EQ(headerProblem(msg.data()), "");
  auto b = msg;
  b[0] = 0x41; // version 0x4101
  EXPECT_NE(headerProblem(b.data()), "");
  b = msg;
  b[1] = 0;
  EXPECT_NE(headerProblem(b.data()), "");
  b = msg;
  b[4] = 0x07; // control character in the type name
  EXPECT_NE(headerProblem(b.data()), "");
  b = msg;
  b[2] = 0; // empty type name
  EXPECT_NE(headerProblem(b.data()), "");
  b = msg;
  b[30] = 'x'; // garbage after the device name's zero
  EXPECT_NE(headerProblem(b.data()), "");
  // Image bytes seen as a header (what a lost sync looks like).
  std::vector<uint8_t> pixels(58, 0x80);
  EXPECT_NE(headerProblem(pixels.data()), "");
}

TEST(IGTLCodec, LibOpenIGTLinkTransformAndTrackingDataDecodeWithOurCodec) {
  const Mat4 T = sampleTransform();
  igtl::Matrix4x4 m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m[r][c] = static_cast<float>(T(r, c));
  igtl::TransformMessage::Pointer tm = igtl::TransformMessage::New();
  tm->SetDeviceName("ProbeToTracker");
  tm->SetMatrix(m);
  tm->SetTimeStamp(123, 0x40000000u);
  tm->Pack();
  const auto* p = static_cast<const uint8_t*>(tm->GetPackPointer());
  const std::vector<uint8_t> msg(p, p + tm->GetPackSize());
  const Parsed parsed = parse(msg);
  EXPECT_EQ(parsed.header.deviceName, "ProbeToTracker");
  EXPECT_EQ(parsed.header.crc, crc64(msg.data() + 58, msg.size() - 58));
  EXPECT_DOUBLE_EQ(timestampToSeconds(parsed.header.timestamp), 123.25);
  EXPECT_LT((decodeTransform(parsed.body.content, parsed.body.contentSize) - T).cwiseAbs().maxCoeff(), 1e-4);

  igtl::TrackingDataMessage::Pointer td = igtl::TrackingDataMessage::New();
  td->SetDeviceName("Tracker");
  for (int i = 0; i < 3; ++i) {
    igtl::TrackingDataElement::Pointer e = igtl::TrackingDataElement::New();
    e->SetName(("Tool" + std::to_string(i)).c_str());
    e->SetType(igtl::TrackingDataElement::TYPE_6D);
    m[0][3] = float(10 * i);
    e->SetMatrix(m);
    td->AddTrackingDataElement(e);
  }
  td->Pack();
  const auto* q = static_cast<const uint8_t*>(td->GetPackPointer());
  const std::vector<uint8_t> tmsg(q, q + td->GetPackSize());
  const Parsed tp = parse(tmsg);
  const auto elements = decodeTrackingData(tp.body.content, tp.body.contentSize);
  ASSERT_EQ(elements.size(), 3u);
  EXPECT_EQ(elements[2].name, "Tool2");
  EXPECT_EQ(elements[2].type, 2);
  EXPECT_NEAR(elements[2].matrix(0, 3), 20.0, 1e-5);
  EXPECT_NEAR(elements[1].matrix(2, 3), T(2, 3), 1e-3);
}

TEST(IGTLCodec, ImagesRoundTripWithLibOpenIGTLinkBothWays) {
  // libOpenIGTLink -> ours: a 16-bit image with an oblique orientation and spacing.
  igtl::ImageMessage::Pointer im = igtl::ImageMessage::New();
  int size[3] = {7, 5, 1};
  float spacing[3] = {0.5f, 0.25f, 2.0f};
  im->SetDimensions(size);
  im->SetSpacing(spacing);
  im->SetScalarType(igtl::ImageMessage::TYPE_UINT16);
  // 1.11 declares big-endian voxels unless told and never swaps them: the sender must say
  // which order it fills in (Plus does).
  im->SetEndian(igtl::ImageMessage::ENDIAN_LITTLE);
  im->SetDeviceName("Image_Reference");
  im->AllocateScalars();
  auto* px = static_cast<uint16_t*>(im->GetScalarPointer());
  for (int i = 0; i < 35; ++i) px[i] = static_cast<uint16_t>(1000 + 37 * i);
  const Mat3 R = rotationFromEulerXYZ(Vec3(0.1, 0.2, 0.3));
  igtl::Matrix4x4 m;
  igtl::IdentityMatrix(m);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m[r][c] = static_cast<float>(R(r, c));
  m[0][3] = 5;
  m[1][3] = -6;
  m[2][3] = 7;
  im->SetMatrix(m);
  im->Pack();
  const auto* p = static_cast<const uint8_t*>(im->GetPackPointer());
  const std::vector<uint8_t> msg(p, p + im->GetPackSize());
  const Parsed parsed = parse(msg);
  const ImageContent ours = decodeImage(parsed.body.content, parsed.body.contentSize);
  EXPECT_EQ(ours.size[0], 7);
  EXPECT_EQ(ours.size[1], 5);
  EXPECT_EQ(ours.pixels.type(), CV_16UC1);
  EXPECT_EQ(ours.pixels.cols, 7);
  EXPECT_EQ(ours.pixels.rows, 5);
  EXPECT_EQ(ours.pixels.at<uint16_t>(2, 3), 1000 + 37 * (2 * 7 + 3));
  EXPECT_NEAR(ours.spacing[0], 0.5, 1e-6);
  EXPECT_NEAR(ours.spacing[1], 0.25, 1e-6);
  EXPECT_LT((ours.matrix.topLeftCorner<3, 3>() - R).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_NEAR(ours.matrix(1, 3), -6, 1e-5);

  // ours -> libOpenIGTLink (with its CRC check): an 8-bit RGB frame.
  ImageContent rgb;
  rgb.pixels = cv::Mat(4, 6, CV_8UC3);
  for (int i = 0; i < 72; ++i) rgb.pixels.data[i] = uint8_t(3 * i);
  rgb.spacing = Vec3(0.3, 0.3, 1);
  rgb.matrix.topLeftCorner<3, 3>() = R;
  rgb.matrix(0, 3) = 11;
  const auto bytes = encodeMessage({"IMAGE", "Image_Reference", 5, encodeImage(rgb), {}, 0}, 1);
  igtl::MessageHeader::Pointer h = igtl::MessageHeader::New();
  h->InitPack();
  std::memcpy(h->GetPackPointer(), bytes.data(), 58);
  h->Unpack();
  igtl::ImageMessage::Pointer back = igtl::ImageMessage::New();
  back->SetMessageHeader(h);
  back->AllocatePack();
  ASSERT_EQ(size_t(back->GetPackBodySize()), bytes.size() - 58);
  std::memcpy(back->GetPackBodyPointer(), bytes.data() + 58, bytes.size() - 58);
  ASSERT_TRUE(back->Unpack(1) & igtl::MessageHeader::UNPACK_BODY) << "libOpenIGTLink rejects our CRC";
  int dims[3];
  back->GetDimensions(dims);
  EXPECT_EQ(dims[0], 6);
  EXPECT_EQ(dims[1], 4);
  EXPECT_EQ(back->GetNumComponents(), 3);
  EXPECT_EQ(back->GetEndian(), igtl::ImageMessage::ENDIAN_LITTLE);
  EXPECT_EQ(std::memcmp(back->GetScalarPointer(), rgb.pixels.data, 72), 0);
  float sp[3];
  back->GetSpacing(sp);
  EXPECT_NEAR(sp[0], 0.3, 1e-6);
  igtl::Matrix4x4 bm;
  back->GetMatrix(bm);
  EXPECT_NEAR(bm[0][3], 11, 1e-5);
  EXPECT_NEAR(bm[2][1], R(2, 1), 1e-5);
}

TEST(IGTLCodec, HandBuiltBigEndianImageAndBadImageSizes) {
  // 3x2 int16, big-endian voxels (E = 1), identity geometry, spacing 1.
  Bytes b;
  b.u16(1).u8(1).u8(4).u8(1).u8(2).u16(3).u16(2).u16(1);
  for (float f : {1.f, 0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f}) b.f32(f);
  b.u16(0).u16(0).u16(0).u16(3).u16(2).u16(1);
  for (int i = 0; i < 6; ++i) b.u16(static_cast<uint16_t>(-100 * i));
  ImageContent im = decodeImage(b.v.data(), b.v.size());
  EXPECT_EQ(im.pixels.type(), CV_16SC1);
  EXPECT_EQ(im.pixels.at<int16_t>(1, 2), -500);
  EXPECT_EQ(im.coordinate, 2);
  auto bad = b.v;
  bad.pop_back();
  EXPECT_THROW(decodeImage(bad.data(), bad.size()), InputError); // voxel bytes short
  bad = b.v;
  bad[3] = 9; // scalar type 9
  EXPECT_THROW(decodeImage(bad.data(), bad.size()), InputError);
  bad = b.v;
  bad[65] = 2; // sub-volume offset i = 2 with size 3 leaves the image
  EXPECT_THROW(decodeImage(bad.data(), bad.size()), InputError);
  EXPECT_THROW(decodeImage(b.v.data(), 40), InputError);
}

TEST(IGTLCodec, StatusStringAndPositionAgainstLibOpenIGTLink) {
  igtl::StatusMessage::Pointer sm = igtl::StatusMessage::New();
  sm->SetDeviceName("Tracker");
  sm->SetCode(igtl::StatusMessage::STATUS_NOT_READY);
  sm->SetSubCode(-12345678901LL);
  sm->SetErrorName("NoTool");
  sm->SetStatusString("Needle not in the field");
  sm->Pack();
  const auto* p = static_cast<const uint8_t*>(sm->GetPackPointer());
  const std::vector<uint8_t> bytes(p, p + sm->GetPackSize()); // parsed points into it
  const Parsed parsed = parse(bytes);
  const StatusContent s = decodeStatus(parsed.body.content, parsed.body.contentSize);
  EXPECT_EQ(s.code, 13);
  EXPECT_EQ(statusCodeName(s.code), "NOT_READY");
  EXPECT_EQ(s.subcode, -12345678901LL);
  EXPECT_EQ(s.errorName, "NoTool");
  EXPECT_EQ(s.message, "Needle not in the field");
  // Our encoding is byte-identical to libOpenIGTLink's.
  EXPECT_EQ(encodeStatus(s), std::vector<uint8_t>(parsed.body.content, parsed.body.content + parsed.body.contentSize));

  igtl::StringMessage::Pointer st = igtl::StringMessage::New();
  st->SetDeviceName("CMD_1");
  st->SetString("<Command Name=\"RequestIds\" />");
  st->Pack();
  const auto* q = static_cast<const uint8_t*>(st->GetPackPointer());
  const std::vector<uint8_t> stringBytes(q, q + st->GetPackSize()); // sp points into it
  const Parsed sp = parse(stringBytes);
  EXPECT_EQ(decodeString(sp.body.content, sp.body.contentSize).text, "<Command Name=\"RequestIds\" />");
  auto bad = encodeString({3, "abc"});
  bad.pop_back();
  EXPECT_THROW(decodeString(bad.data(), bad.size()), InputError);

  const Mat4 T = sampleTransform();
  const auto pos = encodePosition(T);
  ASSERT_EQ(pos.size(), 28u);
  const Mat4 back = decodePosition(pos.data(), pos.size());
  EXPECT_LT((back - T).cwiseAbs().maxCoeff(), 1e-4);
  EXPECT_THROW(decodePosition(pos.data(), 27), InputError);
  EXPECT_THROW(decodeTransform(pos.data(), 28), InputError);
}
