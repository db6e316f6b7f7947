// Completeness of a NIfTI file's voxel data, checked before ITK reads it: NIfTI's
// reader (nifti1_io) fills a short read with zeros and reports success, which would
// turn a truncated CT into a silently wrong one. Uses ITK's zlib, which reads plain
// and gzip-compressed files alike.
#include "IO/ITKSupport.h"

#include <itk_zlib.h>

#include <algorithm>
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

} // namespace

std::string niftiDataProblem(const std::string& path) {
  gzFile f = gzopen(path.c_str(), "rb");
  if (!f) return "";
  const std::unique_ptr<gzFile_s, int (*)(gzFile)> closer(f, gzclose);
  unsigned char header[540];
  const int got = gzread(f, header, sizeof header);
  if (got <= 0) return "";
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
