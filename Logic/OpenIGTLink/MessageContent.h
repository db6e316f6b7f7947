#pragma once
// The content section of the OpenIGTLink message types the navigation uses (same layout in
// header versions 1 and 2; Docs/OpenIGTLink.md). Byte layouts and byte order come from
// Debian's libOpenIGTLink 1.11 (igtlutil's C structs) where it has them; STATUS and the
// query bodies are written out here because 1.11 defines them only inside its C++ classes.
// Decoders validate every size before touching the bytes and throw InputError naming the
// field; encoders produce what libOpenIGTLink's classes would send.
#include "Geometry/RigidTransform.h"

#include <opencv2/core.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace mtfn::igtlink {

// TRANSFORM: 12 float32, the upper 3x4 of the matrix column by column (mm).
Mat4 decodeTransform(const uint8_t* content, size_t size);
std::vector<uint8_t> encodeTransform(const Mat4& matrix);

// POSITION (QTRANS): position (mm) and quaternion (ox, oy, oz, w), 28 bytes; also the
// 12-byte (position only) and 24-byte (w implied) variants. Returned as a 4x4.
Mat4 decodePosition(const uint8_t* content, size_t size);
std::vector<uint8_t> encodePosition(const Mat4& matrix);

// TDATA: a list of 70-byte elements (name char[20], type u8, reserved u8, TRANSFORM).
struct TrackingElement {
  std::string name;
  uint8_t type = 2; ///< 1 tracker, 2 6D, 3 3D, 4 5D
  Mat4 matrix = Mat4::Identity();
};
std::vector<TrackingElement> decodeTrackingData(const uint8_t* content, size_t size);
std::vector<uint8_t> encodeTrackingData(const std::vector<TrackingElement>& elements);

// STATUS: code u16, subcode i64, error name char[20], message (zero-terminated).
struct StatusContent {
  uint16_t code = 1; ///< 1 = OK (OpenIGTLink status codes)
  int64_t subcode = 0;
  std::string errorName, message;
};
StatusContent decodeStatus(const uint8_t* content, size_t size);
std::vector<uint8_t> encodeStatus(const StatusContent& status);
/// The name of an OpenIGTLink status code ("OK", "NOT_READY", ...; "CODE_<n>" if unknown).
std::string statusCodeName(uint16_t code);

// STRING: encoding u16 (IANA MIBenum), length u16, the bytes.
struct StringContent {
  uint16_t encoding = 3;
  std::string text;
};
StringContent decodeString(const uint8_t* content, size_t size);
std::vector<uint8_t> encodeString(const StringContent& s);

// STT_TDATA: resolution (ms between frames) i32, coordinate name char[32].
std::vector<uint8_t> encodeStartTrackingData(int32_t resolutionMs, const std::string& coordinateName);

// IMAGE: a 72-byte header (version, components, scalar type, endian, RAS/LPS, size[3],
// 12 floats of geometry, sub-volume offset[3] and size[3]) and the sub-volume's voxels.
struct ImageContent {
  int size[3] = {0, 0, 0}; ///< whole image, voxels (i, j, k)
  int subvolumeOffset[3] = {0, 0, 0};
  int subvolumeSize[3] = {0, 0, 0}; ///< what `pixels` holds
  int scalarType = 3; ///< OpenIGTLink scalar type: 2 int8, 3 uint8, 4 int16, 5 uint16, 6 int32, 10 float32, 11 float64
  int components = 1; ///< 1 grey, 3 RGB (interleaved)
  int coordinate = 2; ///< 1 RAS, 2 LPS
  Vec3 spacing{1, 1, 1}; ///< mm per voxel along i, j, k
  /// Direction of i, j, k (unit columns) and the image centre (mm), as OpenIGTLink sends
  /// them: x = R diag(spacing) (ijk - (size - 1) / 2) + centre.
  Mat4 matrix = Mat4::Identity();
  /// subvolumeSize[0] columns, subvolumeSize[1] * subvolumeSize[2] rows, host byte order.
  cv::Mat pixels;
};
/// InputError for: fewer than 72 bytes, unknown scalar type, 0 or more than 4 components,
/// a sub-volume outside the image, voxel bytes not matching the sub-volume, a degenerate
/// geometry matrix, uint32 voxels (no OpenCV type).
ImageContent decodeImage(const uint8_t* content, size_t size);
/// A whole 2D image (pixels: CV_8U/16U/16S/32F, 1 or 3 channels) with the geometry given.
std::vector<uint8_t> encodeImage(const ImageContent& image);

} // namespace mtfn::igtlink
