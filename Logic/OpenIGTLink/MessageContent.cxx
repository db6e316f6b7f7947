#include "OpenIGTLink/MessageContent.h"

#include "Core/Error.h"

#include <igtl_image.h>
#include <igtl_position.h>
#include <igtl_string.h>
#include <igtl_tdata.h>
#include <igtl_transform.h>

#include <Eigen/Geometry>

#include <cmath>
#include <cstring>

namespace mtfn::igtlink {

namespace {

void need(size_t size, size_t atLeast, const char* what) {
  if (size < atLeast)
    throw InputError(std::string(what) + " content of " + std::to_string(size) + " bytes is shorter than " +
                     std::to_string(atLeast));
}

Mat4 fromIgtl12(const igtl_float32* t, const char* what) {
  Mat4 m = Mat4::Identity();
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 3; ++r) m(r, c) = t[3 * c + r];
  if (!m.allFinite()) throw InputError(std::string(what) + " matrix has a non-finite entry");
  return m;
}

void toIgtl12(const Mat4& m, igtl_float32* t) {
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 3; ++r) t[3 * c + r] = static_cast<igtl_float32>(m(r, c));
}

std::string fixedString(const char* s, size_t n) {
  size_t len = 0;
  while (len < n && s[len] != '\0') ++len;
  return std::string(s, len);
}

uint16_t be16(const uint8_t* p) { return static_cast<uint16_t>((p[0] << 8) | p[1]); }

int cvDepth(int scalarType) {
  switch (scalarType) {
    case IGTL_IMAGE_STYPE_TYPE_INT8: return CV_8S;
    case IGTL_IMAGE_STYPE_TYPE_UINT8: return CV_8U;
    case IGTL_IMAGE_STYPE_TYPE_INT16: return CV_16S;
    case IGTL_IMAGE_STYPE_TYPE_UINT16: return CV_16U;
    case IGTL_IMAGE_STYPE_TYPE_INT32: return CV_32S;
    case IGTL_IMAGE_STYPE_TYPE_FLOAT32: return CV_32F;
    case IGTL_IMAGE_STYPE_TYPE_FLOAT64: return CV_64F;
    default: return -1;
  }
}

int scalarTypeOf(int depth) {
  switch (depth) {
    case CV_8S: return IGTL_IMAGE_STYPE_TYPE_INT8;
    case CV_8U: return IGTL_IMAGE_STYPE_TYPE_UINT8;
    case CV_16S: return IGTL_IMAGE_STYPE_TYPE_INT16;
    case CV_16U: return IGTL_IMAGE_STYPE_TYPE_UINT16;
    case CV_32S: return IGTL_IMAGE_STYPE_TYPE_INT32;
    case CV_32F: return IGTL_IMAGE_STYPE_TYPE_FLOAT32;
    case CV_64F: return IGTL_IMAGE_STYPE_TYPE_FLOAT64;
    default: return -1;
  }
}

bool hostIsLittleEndian() {
  const uint16_t one = 1;
  uint8_t b;
  std::memcpy(&b, &one, 1);
  return b == 1;
}

} // namespace

Mat4 decodeTransform(const uint8_t* content, size_t size) {
  if (size != IGTL_TRANSFORM_SIZE)
    throw InputError("TRANSFORM content is " + std::to_string(size) + " bytes, expected 48");
  igtl_float32 t[12];
  std::memcpy(t, content, sizeof t);
  igtl_transform_convert_byte_order(t);
  return fromIgtl12(t, "TRANSFORM");
}

std::vector<uint8_t> encodeTransform(const Mat4& matrix) {
  igtl_float32 t[12];
  toIgtl12(matrix, t);
  igtl_transform_convert_byte_order(t);
  std::vector<uint8_t> out(sizeof t);
  std::memcpy(out.data(), t, sizeof t);
  return out;
}

Mat4 decodePosition(const uint8_t* content, size_t size) {
  igtl_position p;
  std::memset(&p, 0, sizeof p);
  if (size == IGTL_POSITION_MESSAGE_DEFAULT_SIZE) {
    std::memcpy(&p, content, size);
    igtl_position_convert_byte_order(&p);
  } else if (size == IGTL_POSITION_MESSAGE_WITH_QUATERNION3_SIZE) {
    std::memcpy(&p, content, size);
    igtl_position_convert_byte_order_quaternion3(&p);
    const double s = 1.0 - double(p.quaternion[0]) * p.quaternion[0] - double(p.quaternion[1]) * p.quaternion[1] -
                     double(p.quaternion[2]) * p.quaternion[2];
    p.quaternion[3] = static_cast<igtl_float32>(std::sqrt(std::max(0.0, s)));
  } else if (size == IGTL_POSITION_MESSAGE_POSITON_ONLY_SIZE) {
    std::memcpy(&p, content, size);
    igtl_position_convert_byte_order_position_only(&p);
    p.quaternion[3] = 1;
  } else {
    throw InputError("POSITION content is " + std::to_string(size) + " bytes, expected 12, 24 or 28");
  }
  const Eigen::Quaterniond q(p.quaternion[3], p.quaternion[0], p.quaternion[1], p.quaternion[2]);
  if (!q.coeffs().allFinite() || !(q.norm() > 1e-6)) throw InputError("POSITION quaternion is zero or not finite");
  const Vec3 t(p.position[0], p.position[1], p.position[2]);
  if (!t.allFinite()) throw InputError("POSITION position is not finite");
  return makeRigid(q.normalized().toRotationMatrix(), t);
}

std::vector<uint8_t> encodePosition(const Mat4& matrix) {
  const Eigen::Quaterniond q(Mat3(matrix.topLeftCorner<3, 3>()));
  igtl_position p;
  for (int i = 0; i < 3; ++i) p.position[i] = static_cast<igtl_float32>(matrix(i, 3));
  p.quaternion[0] = static_cast<igtl_float32>(q.x());
  p.quaternion[1] = static_cast<igtl_float32>(q.y());
  p.quaternion[2] = static_cast<igtl_float32>(q.z());
  p.quaternion[3] = static_cast<igtl_float32>(q.w());
  igtl_position_convert_byte_order(&p);
  std::vector<uint8_t> out(IGTL_POSITION_MESSAGE_DEFAULT_SIZE);
  std::memcpy(out.data(), &p, out.size());
  return out;
}

std::vector<TrackingElement> decodeTrackingData(const uint8_t* content, size_t size) {
  static_assert(sizeof(igtl_tdata_element) == IGTL_TDATA_ELEMENT_SIZE, "libOpenIGTLink's TDATA layout");
  if (size % IGTL_TDATA_ELEMENT_SIZE != 0)
    throw InputError("TDATA content of " + std::to_string(size) + " bytes is not a multiple of the 70-byte element");
  const size_t n = size / IGTL_TDATA_ELEMENT_SIZE;
  std::vector<igtl_tdata_element> raw(n);
  if (n) std::memcpy(raw.data(), content, size);
  igtl_tdata_convert_byte_order(raw.data(), static_cast<int>(n));
  std::vector<TrackingElement> out(n);
  for (size_t i = 0; i < n; ++i) {
    out[i].name = fixedString(raw[i].name, IGTL_TDATA_LEN_NAME);
    out[i].type = raw[i].type;
    // The element is packed (70 bytes): its floats are not 4-byte aligned, so they are
    // copied out before being read as floats (UBSan: misaligned load).
    igtl_float32 t[12];
    std::memcpy(t, raw[i].transform, sizeof t);
    out[i].matrix = fromIgtl12(t, "TDATA element");
  }
  return out;
}

std::vector<uint8_t> encodeTrackingData(const std::vector<TrackingElement>& elements) {
  std::vector<igtl_tdata_element> raw(elements.size());
  for (size_t i = 0; i < elements.size(); ++i) {
    if (elements[i].name.size() > IGTL_TDATA_LEN_NAME)
      throw InputError("TDATA element name '" + elements[i].name + "' is longer than 20 characters");
    std::memset(&raw[i], 0, sizeof raw[i]);
    std::memcpy(raw[i].name, elements[i].name.data(), elements[i].name.size());
    raw[i].type = elements[i].type;
    igtl_float32 t[12]; // aligned; the packed element's are not (see decodeTrackingData)
    toIgtl12(elements[i].matrix, t);
    std::memcpy(raw[i].transform, t, sizeof t);
  }
  igtl_tdata_convert_byte_order(raw.data(), static_cast<int>(raw.size()));
  std::vector<uint8_t> out(raw.size() * IGTL_TDATA_ELEMENT_SIZE);
  if (!raw.empty()) std::memcpy(out.data(), raw.data(), out.size());
  return out;
}

// STATUS layout (30 bytes + message): code u16 | subcode i64 | error name char[20] | message.
StatusContent decodeStatus(const uint8_t* content, size_t size) {
  need(size, 30, "STATUS");
  StatusContent s;
  s.code = be16(content);
  uint64_t sub = 0;
  for (int i = 0; i < 8; ++i) sub = (sub << 8) | content[2 + i];
  s.subcode = static_cast<int64_t>(sub);
  s.errorName = fixedString(reinterpret_cast<const char*>(content + 10), 20);
  s.message = fixedString(reinterpret_cast<const char*>(content + 30), size - 30);
  return s;
}

std::vector<uint8_t> encodeStatus(const StatusContent& s) {
  if (s.errorName.size() > 20) throw InputError("STATUS error name '" + s.errorName + "' is longer than 20 characters");
  std::vector<uint8_t> out(30, 0);
  out[0] = uint8_t(s.code >> 8);
  out[1] = uint8_t(s.code);
  const uint64_t sub = static_cast<uint64_t>(s.subcode);
  for (int i = 0; i < 8; ++i) out[2 + i] = uint8_t(sub >> (56 - 8 * i));
  std::memcpy(out.data() + 10, s.errorName.data(), s.errorName.size());
  out.insert(out.end(), s.message.begin(), s.message.end());
  out.push_back(0);
  return out;
}

std::string statusCodeName(uint16_t code) {
  static const char* names[] = {"INVALID",
                                "OK",
                                "UNKNOWN_ERROR",
                                "PANICK_MODE",
                                "NOT_FOUND",
                                "ACCESS_DENIED",
                                "BUSY",
                                "TIME_OUT",
                                "OVERFLOW",
                                "CHECKSUM_ERROR",
                                "CONFIG_ERROR",
                                "RESOURCE_ERROR",
                                "ILLEGAL_INSTRUCTION",
                                "NOT_READY",
                                "MANUAL_MODE",
                                "DISABLED",
                                "NOT_PRESENT",
                                "UNKNOWN_VERSION",
                                "HARDWARE_FAILURE",
                                "SHUTTING_DOWN"};
  if (code < sizeof names / sizeof names[0]) return names[code];
  return "CODE_" + std::to_string(code);
}

StringContent decodeString(const uint8_t* content, size_t size) {
  need(size, IGTL_STRING_HEADER_SIZE, "STRING");
  igtl_string_header h;
  std::memcpy(&h, content, IGTL_STRING_HEADER_SIZE);
  igtl_string_convert_byte_order(&h);
  if (IGTL_STRING_HEADER_SIZE + size_t(h.length) != size)
    throw InputError("STRING length field " + std::to_string(h.length) + " does not match the " +
                     std::to_string(size - IGTL_STRING_HEADER_SIZE) + " bytes that follow");
  return {h.encoding, std::string(reinterpret_cast<const char*>(content + IGTL_STRING_HEADER_SIZE), h.length)};
}

std::vector<uint8_t> encodeString(const StringContent& s) {
  if (s.text.size() > 0xffff) throw InputError("STRING longer than 65535 bytes");
  igtl_string_header h;
  h.encoding = s.encoding;
  h.length = static_cast<igtl_uint16>(s.text.size());
  igtl_string_convert_byte_order(&h);
  std::vector<uint8_t> out(IGTL_STRING_HEADER_SIZE);
  std::memcpy(out.data(), &h, IGTL_STRING_HEADER_SIZE);
  out.insert(out.end(), s.text.begin(), s.text.end());
  return out;
}

std::vector<uint8_t> encodeStartTrackingData(int32_t resolutionMs, const std::string& coordinateName) {
  igtl_stt_tdata s;
  std::memset(&s, 0, sizeof s);
  s.resolution = resolutionMs;
  std::memcpy(s.coord_name, coordinateName.data(),
              std::min<size_t>(coordinateName.size(), IGTL_STT_TDATA_LEN_COORDNAME));
  igtl_stt_tdata_convert_byte_order(&s);
  std::vector<uint8_t> out(IGTL_STT_TDATA_SIZE);
  std::memcpy(out.data(), &s, out.size());
  return out;
}

ImageContent decodeImage(const uint8_t* content, size_t size) {
  static_assert(sizeof(igtl_image_header) == IGTL_IMAGE_HEADER_SIZE, "libOpenIGTLink's IMAGE layout");
  need(size, IGTL_IMAGE_HEADER_SIZE, "IMAGE");
  igtl_image_header h;
  std::memcpy(&h, content, IGTL_IMAGE_HEADER_SIZE);
  igtl_image_convert_byte_order(&h);
  ImageContent im;
  im.scalarType = h.scalar_type;
  im.components = h.num_components;
  im.coordinate = h.coord;
  for (int i = 0; i < 3; ++i) {
    im.size[i] = h.size[i];
    im.subvolumeOffset[i] = h.subvol_offset[i];
    im.subvolumeSize[i] = h.subvol_size[i];
  }
  const int depth = cvDepth(h.scalar_type);
  if (h.scalar_type == IGTL_IMAGE_STYPE_TYPE_UINT32) throw InputError("IMAGE with uint32 voxels is not supported");
  if (depth < 0) throw InputError("IMAGE scalar type " + std::to_string(h.scalar_type) + " is unknown");
  if (h.num_components < 1 || h.num_components > 4)
    throw InputError("IMAGE has " + std::to_string(h.num_components) + " components (1 to 4 supported)");
  if (h.endian != IGTL_IMAGE_ENDIAN_BIG && h.endian != IGTL_IMAGE_ENDIAN_LITTLE)
    throw InputError("IMAGE endian field " + std::to_string(h.endian) + " is neither 1 (big) nor 2 (little)");
  for (int i = 0; i < 3; ++i) {
    if (im.subvolumeSize[i] == 0) throw InputError("IMAGE sub-volume size " + std::to_string(i) + " is 0");
    if (im.subvolumeOffset[i] + im.subvolumeSize[i] > im.size[i])
      throw InputError("IMAGE sub-volume (offset " + std::to_string(im.subvolumeOffset[i]) + ", size " +
                       std::to_string(im.subvolumeSize[i]) + ") leaves the image of size " +
                       std::to_string(im.size[i]) + " along axis " + std::to_string(i));
  }
  const size_t elem = CV_ELEM_SIZE1(depth) * size_t(im.components);
  const size_t expected = size_t(im.subvolumeSize[0]) * im.subvolumeSize[1] * im.subvolumeSize[2] * elem;
  if (size - IGTL_IMAGE_HEADER_SIZE != expected)
    throw InputError("IMAGE carries " + std::to_string(size - IGTL_IMAGE_HEADER_SIZE) +
                     " voxel bytes, its sub-volume needs " + std::to_string(expected));
  float spacing[3], origin[3], ni[3], nj[3], nk[3];
  igtl_image_get_matrix(spacing, origin, ni, nj, nk, &h);
  im.matrix = Mat4::Identity();
  for (int r = 0; r < 3; ++r) {
    im.matrix(r, 0) = ni[r];
    im.matrix(r, 1) = nj[r];
    im.matrix(r, 2) = nk[r];
    im.matrix(r, 3) = origin[r];
  }
  im.spacing = Vec3(spacing[0], spacing[1], spacing[2]);
  if (!im.matrix.allFinite() || !im.spacing.allFinite() || !(im.spacing.minCoeff() > 0))
    throw InputError("IMAGE geometry matrix is degenerate (a zero-length or non-finite axis)");
  im.pixels.create(im.subvolumeSize[1] * im.subvolumeSize[2], im.subvolumeSize[0], CV_MAKETYPE(depth, im.components));
  std::memcpy(im.pixels.data, content + IGTL_IMAGE_HEADER_SIZE, expected);
  const bool dataBig = h.endian == IGTL_IMAGE_ENDIAN_BIG;
  const size_t s1 = CV_ELEM_SIZE1(depth);
  if (s1 > 1 && dataBig == hostIsLittleEndian()) {
    uint8_t* p = im.pixels.data;
    for (size_t i = 0; i < expected; i += s1) std::reverse(p + i, p + i + s1);
  }
  return im;
}

std::vector<uint8_t> encodeImage(const ImageContent& im) {
  if (im.pixels.empty() || !im.pixels.isContinuous()) throw InputError("IMAGE to send has no (continuous) pixels");
  const int scalar = scalarTypeOf(im.pixels.depth());
  if (scalar < 0) throw InputError("IMAGE to send has an unsupported pixel depth");
  if (im.pixels.cols > 0xffff || im.pixels.rows > 0xffff) throw InputError("IMAGE to send is larger than 65535 pixels");
  igtl_image_header h;
  std::memset(&h, 0, sizeof h);
  h.version = IGTL_IMAGE_HEADER_VERSION;
  h.num_components = static_cast<igtl_uint8>(im.pixels.channels());
  h.scalar_type = static_cast<igtl_uint8>(scalar);
  h.endian = hostIsLittleEndian() ? IGTL_IMAGE_ENDIAN_LITTLE : IGTL_IMAGE_ENDIAN_BIG;
  h.coord = static_cast<igtl_uint8>(im.coordinate);
  h.size[0] = h.subvol_size[0] = static_cast<igtl_uint16>(im.pixels.cols);
  h.size[1] = h.subvol_size[1] = static_cast<igtl_uint16>(im.pixels.rows);
  h.size[2] = h.subvol_size[2] = 1;
  float spacing[3], origin[3], ni[3], nj[3], nk[3];
  for (int r = 0; r < 3; ++r) {
    spacing[r] = static_cast<float>(im.spacing[r]);
    origin[r] = static_cast<float>(im.matrix(r, 3));
    ni[r] = static_cast<float>(im.matrix(r, 0));
    nj[r] = static_cast<float>(im.matrix(r, 1));
    nk[r] = static_cast<float>(im.matrix(r, 2));
  }
  igtl_image_set_matrix(spacing, origin, ni, nj, nk, &h);
  igtl_image_convert_byte_order(&h);
  const size_t bytes = im.pixels.total() * im.pixels.elemSize();
  std::vector<uint8_t> out(IGTL_IMAGE_HEADER_SIZE + bytes);
  std::memcpy(out.data(), &h, IGTL_IMAGE_HEADER_SIZE);
  std::memcpy(out.data() + IGTL_IMAGE_HEADER_SIZE, im.pixels.data, bytes);
  return out;
}

} // namespace mtfn::igtlink
