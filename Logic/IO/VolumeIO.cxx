// VolumeIO.h: format choice, validation and atomic writing on the engine's side; the
// ITK work happens behind ITKBridge.h (ITK and the system Eigen cannot share a
// translation unit, Docs/Dependencies.md).
#include "IO/VolumeIO.h"

#include "Core/Error.h"
#include "IO/AtomicFile.h"
#include "IO/DetachedWrite.h"
#include "IO/FileName.h"
#include "IO/ITKBridge.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

namespace mtfn {
namespace {

namespace fs = std::filesystem;
using itkbridge::FileFormat;

struct FileKind {
  FileFormat format;
  bool detached; ///< header and data in two files (.nhdr, .mhd)
};

const char* const kSupported = "supported: .nrrd, .nhdr, .mha, .mhd, .nii, .nii.gz, or a DICOM series folder";

std::optional<FileKind> fileKind(const std::string& path) {
  if (hasExtension(path, ".nrrd")) return FileKind{FileFormat::Nrrd, false};
  if (hasExtension(path, ".nhdr")) return FileKind{FileFormat::Nrrd, true};
  if (hasExtension(path, ".mha")) return FileKind{FileFormat::MetaImage, false};
  if (hasExtension(path, ".mhd")) return FileKind{FileFormat::MetaImage, true};
  if (hasExtension(path, ".nii") || hasExtension(path, ".nii.gz")) return FileKind{FileFormat::Nifti, false};
  return std::nullopt;
}

VolumeF fromRaw(itkbridge::RawImage&& raw) {
  VolumeF v;
  v.size = raw.size;
  for (int r = 0; r < 3; ++r) {
    v.spacing[r] = raw.spacing[r];
    v.origin[r] = raw.origin[r];
    for (int c = 0; c < 3; ++c) v.direction(r, c) = raw.direction[r * 3 + c];
  }
  v.voxels = std::move(raw.values);
  return v;
}

itkbridge::RawImage toRaw(const VolumeF& v) {
  itkbridge::RawImage raw;
  raw.dimensions = 3;
  raw.size = v.size;
  for (int r = 0; r < 3; ++r) {
    raw.spacing[r] = v.spacing[r];
    raw.origin[r] = v.origin[r];
    for (int c = 0; c < 3; ++c) raw.direction[r * 3 + c] = v.direction(r, c);
  }
  raw.values = v.voxels;
  return raw;
}

/// "" when every voxel is an integer within Int16, else which voxel is not.
std::string int16Problem(const VolumeF& v) {
  for (int k = 0; k < v.size[2]; ++k) {
    for (int j = 0; j < v.size[1]; ++j) {
      for (int i = 0; i < v.size[0]; ++i) {
        const float x = v.at(i, j, k);
        if (!(x >= -32768.0f && x <= 32767.0f) || x != std::nearbyint(x)) {
          std::ostringstream s;
          s << "voxel (" << i << ", " << j << ", " << k << ") = " << x
            << " is not an integer within [-32768, 32767], as Int16 storage requires";
          return s.str();
        }
      }
    }
  }
  return "";
}

/// Why `path` cannot be opened for reading, or "" when it can.
std::string unreadable(const std::string& path) {
  std::ifstream probe(path, std::ios::binary);
  if (probe) return "";
  return std::string("it cannot be opened (") + std::strerror(errno) + ")";
}

/// A folder path without trailing separators, so that its parent and name are defined.
std::string trimFolder(const std::string& folder) {
  std::string out = folder;
  while (out.size() > 1 && out.back() == '/') out.pop_back();
  return out;
}

/// The same voxels at the same physical positions with the k axis reversed.
VolumeF reverseSlices(const VolumeF& v) {
  VolumeF out = v;
  out.origin = v.physicalPoint(Vec3(0, 0, v.size[2] - 1));
  out.direction.col(2) = -v.direction.col(2);
  const size_t slice = static_cast<size_t>(v.size[0]) * v.size[1];
  for (int k = 0; k < v.size[2]; ++k) {
    std::copy_n(v.voxels.begin() + slice * k, slice, out.voxels.begin() + slice * (v.size[2] - 1 - k));
  }
  return out;
}

/// The same values, NaN equal to NaN and -0 to +0 (an integer file stores no sign of zero).
bool sameValues(const std::vector<float>& a, const std::vector<float>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (!(a[i] == b[i] || (std::isnan(a[i]) && std::isnan(b[i])))) return false;
  return true;
}

/// ITK's writers (teem for NRRD, MetaIO, nifti1_io) meet a short write - a full disk, a
/// quota - with a console message at most and return normally, which would rename a cut
/// file into place as if complete. So every written file is read back, before the rename.
void verifyWritten(const std::string& file, const VolumeF& expected, const std::string& what) {
  try {
    const VolumeF back = readVolume(file);
    if (back.size != expected.size || !sameValues(back.voxels, expected.voxels))
      throw InputError("it reads back with other values");
  } catch (const InputError& e) {
    throw InputError(what + "the written file does not read back (disk full?): " + e.what());
  }
}

} // namespace

VolumeF readVolume(const std::string& path) {
  const std::string what = "cannot read volume " + path + ": ";
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (!fs::exists(status)) throw InputError(what + "no such file or folder");

  itkbridge::RawImage raw;
  try {
    if (fs::is_directory(status)) {
      raw = itkbridge::readDicomSeries(path);
    } else {
      const auto kind = fileKind(path);
      if (!kind) throw InputError(std::string("unknown file extension (") + kSupported + ")");
      const std::string problem = unreadable(path);
      if (!problem.empty()) throw InputError(problem);
      raw = itkbridge::readImageFile(path, kind->format);
      if (raw.dimensions != 3) throw InputError("it is a 2D image; a volume needs 3 dimensions");
    }
  } catch (const InputError& e) { throw InputError(what + e.what()); }
  VolumeF volume = fromRaw(std::move(raw));
  const std::string problem = volumeProblem(volume);
  if (!problem.empty()) throw InputError(what + problem);
  return volume;
}

void writeVolume(const VolumeF& volume, const std::string& path, VoxelType onDisk, bool compress) {
  const std::string what = "cannot write volume " + path + ": ";
  const auto kind = fileKind(path);
  if (!kind)
    throw InputError(what + "unknown file extension (" + kSupported + "; a DICOM series needs writeDicomSeries)");
  std::string problem = volumeProblem(volume);
  if (problem.empty() && onDisk == VoxelType::Int16) problem = int16Problem(volume);
  if (!problem.empty()) throw InputError(what + problem);
  const fs::path parent = fs::path(path).parent_path();
  std::error_code ec;
  if (!parent.empty() && !fs::is_directory(parent, ec)) throw InputError(what + "its folder does not exist");

  const itkbridge::RawImage raw = toRaw(volume);
  const auto disk = onDisk == VoxelType::Int16 ? itkbridge::DiskScalar::Int16 : itkbridge::DiskScalar::Float32;
  const auto write = [&](const std::string& file) {
    try {
      itkbridge::writeImageFile(raw, file, kind->format, disk, compress);
    } catch (const InputError& e) { throw InputError(what + e.what()); }
    verifyWritten(file, volume, what);
  };
  if (kind->detached) {
    writeDetachedAtomically(path, write);
  } else {
    writeAtomically(path, write);
  }
}

void writeDicomSeries(const VolumeF& volume, const std::string& folderPath) {
  const std::string folder = trimFolder(folderPath);
  const std::string what = "cannot write DICOM series " + folder + ": ";
  std::string problem = volumeProblem(volume);
  if (problem.empty()) problem = int16Problem(volume);
  if (!problem.empty()) throw InputError(what + problem);
  std::error_code ec;
  if (fs::exists(folder, ec) && !(fs::is_directory(folder, ec) && fs::is_empty(folder, ec)))
    throw InputError(what + "it exists and is not an empty folder");

  const itkbridge::RawImage raw = toRaw(volume.direction.determinant() < 0 ? reverseSlices(volume) : volume);
  const std::string scratch = temporarySibling(folder);
  try {
    fs::create_directory(scratch);
    itkbridge::writeDicomSeries(raw, scratch);
    // GDCM, like ITK's other writers, may meet a full disk without an error: read it back.
    try {
      const VolumeF back = readVolume(scratch);
      if (back.size != raw.size || !sameValues(back.voxels, raw.values))
        throw InputError("it reads back with other values");
    } catch (const InputError& e) {
      throw InputError(std::string("the written series does not read back (disk full?): ") + e.what());
    }
    fs::rename(scratch, folder); // atomic; replaces an empty folder
  } catch (const InputError& e) {
    fs::remove_all(scratch, ec);
    throw InputError(what + e.what());
  } catch (const fs::filesystem_error& e) {
    fs::remove_all(scratch, ec);
    throw InputError(what + e.code().message());
  }
}

} // namespace mtfn
