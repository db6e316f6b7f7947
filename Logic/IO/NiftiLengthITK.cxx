// A NIfTI file's geometry and the completeness of its voxel data, checked before ITK reads
// it: NIfTI's reader (nifti1_io) fills a short read with zeros and reports success, which
// would turn a truncated CT into a silently wrong one, takes a bad pixdim for 1 mm, and ITK
// aborts on a non-finite sform. Uses ITK's zlib, which reads plain
// and gzip-compressed files alike.
#include "IO/ITKSupport.h"

#include <itk_zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <memory>
#include <sstream>
#include <vector>

namespace mtfn::itkbridge {
namespace {

template <class T>
T field(const unsigned char* header, size_t at, bool swap) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, header + at, sizeof(T));
  if (swap) std::reverse(b, b + sizeof(T));
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}

struct Declared {
  bool known = false;
  double bytes = 0; ///< vox_offset + voxel data
};

/// What a NIfTI-1 (348-byte) or NIfTI-2 (540-byte) header declares, either byte order.
Declared declared(const unsigned char* h, size_t got) {
  Declared d;
  for (const bool swap : {false, true}) {
    if (got < 348) return d;
    const std::int32_t sizeofHdr = field<std::int32_t>(h, 0, swap);
    double voxels = 1, bitpix = 0, offset = 0;
    if (sizeofHdr == 348) {
      const int nd = field<std::int16_t>(h, 40, swap);
      if (nd < 1 || nd > 7) return d;
      for (int i = 1; i <= nd; ++i) voxels *= field<std::int16_t>(h, 40 + 2 * i, swap);
      bitpix = field<std::int16_t>(h, 72, swap);
      offset = field<float>(h, 108, swap);
    } else if (sizeofHdr == 540 && got >= 540) {
      const std::int64_t nd = field<std::int64_t>(h, 16, swap);
      if (nd < 1 || nd > 7) return d;
      for (int i = 1; i <= nd; ++i) voxels *= static_cast<double>(field<std::int64_t>(h, 16 + 8 * i, swap));
      bitpix = field<std::int16_t>(h, 14, swap);
      offset = static_cast<double>(field<std::int64_t>(h, 168, swap));
    } else {
      continue;
    }
    if (voxels <= 0 || bitpix <= 0 || offset < 0) return d;
    d.known = true;
    d.bytes = offset + voxels * bitpix / 8;
    return d;
  }
  return d;
}

/// Why the header's geometry is unusable, or "": nifti1_io replaces a pixdim that is not
/// positive (NaN, 0, negative) by 1 mm without a word, and ITK aborts the process on a
/// non-finite sform (VNL's matrix inverse), so both are checked before ITK sees the file.
std::string geometryProblem(const unsigned char* h, size_t got) {
  for (const bool swap : {false, true}) {
    if (got < 348) return "";
    const std::int32_t sizeofHdr = field<std::int32_t>(h, 0, swap);
    const bool one = sizeofHdr == 348, two = sizeofHdr == 540 && got >= 540;
    if (!one && !two) continue;
    auto real = [&](size_t at1, size_t at2) {
      return one ? static_cast<double>(field<float>(h, at1, swap)) : field<double>(h, at2, swap);
    };
    const long nd = one ? field<std::int16_t>(h, 40, swap) : static_cast<long>(field<std::int64_t>(h, 16, swap));
    if (nd < 1 || nd > 7) return ""; // nifti1_io refuses it with its own message
    std::ostringstream s;
    s.precision(9);
    for (long i = 1; i <= std::min(nd, 3L); ++i) {
      const double p = real(76 + 4 * i, 104 + 8 * i);
      if (!(std::isfinite(p) && p > 0)) {
        s << "its header's pixdim[" << i << "] = " << p << " is not a positive voxel size";
        return s.str();
      }
    }
    const int qformCode = one ? field<std::int16_t>(h, 252, swap) : field<std::int32_t>(h, 344, swap);
    const int sformCode = one ? field<std::int16_t>(h, 254, swap) : field<std::int32_t>(h, 348, swap);
    if (qformCode > 0) {
      double q[6];
      for (int k = 0; k < 6; ++k) q[k] = real(256 + 4 * k, 352 + 8 * k);
      for (double v : q)
        if (!std::isfinite(v)) return "its header's qform (quatern_b..qoffset_z) is not finite";
      if (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] > 1 + 1e-6) return "its header's qform quaternion is longer than 1";
    }
    if (sformCode > 0) {
      double m[12];
      for (int k = 0; k < 12; ++k) m[k] = real(280 + 4 * k, 400 + 8 * k);
      for (double v : m)
        if (!std::isfinite(v)) return "its header's sform (srow_x, srow_y, srow_z) is not finite";
      const double det = m[0] * (m[5] * m[10] - m[6] * m[9]) - m[1] * (m[4] * m[10] - m[6] * m[8]) +
                         m[2] * (m[4] * m[9] - m[5] * m[8]);
      if (!(std::abs(det) > 1e-12)) return "its header's sform is singular (no voxel size or direction)";
    }
    return "";
  }
  return "";
}

} // namespace

std::string niftiDataProblem(const std::string& path) {
  gzFile f = gzopen(path.c_str(), "rb");
  if (!f) return "";
  const std::unique_ptr<gzFile_s, int (*)(gzFile)> closer(f, gzclose);
  unsigned char header[540];
  const int got = gzread(f, header, sizeof header);
  if (got <= 0) return "";
  if (const std::string g = geometryProblem(header, static_cast<size_t>(got)); !g.empty()) return g;
  const Declared want = declared(header, static_cast<size_t>(got));
  if (!want.known) return "";

  double have = got;
  if (gzdirect(f)) {
    std::error_code ec;
    have = static_cast<double>(std::filesystem::file_size(path, ec));
  } else {
    std::vector<unsigned char> chunk(1 << 20);
    int n = 0;
    while ((n = gzread(f, chunk.data(), static_cast<unsigned>(chunk.size()))) > 0) have += n;
  }
  if (have >= want.bytes) return "";
  std::ostringstream s;
  s.precision(15);
  s << "its voxel data is incomplete: the header declares " << want.bytes << " bytes, the file holds " << have
    << " (truncated file?)";
  return s.str();
}

} // namespace mtfn::itkbridge
