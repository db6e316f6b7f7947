#pragma once
// Plain-data boundary between the engine and the translation units that include ITK
// (*ITK.cxx). ITK 5.2 bundles Eigen 3.3, which breaks any translation unit that also
// includes the system Eigen 3.4 (Docs/Dependencies.md), so this header includes neither: the
// ITK side sees only arrays and vectors, VolumeIO.cxx / ImageIO.cxx convert.
// Every function throws mtfn::InputError whose message says what is wrong; the caller
// prefixes the path (the write functions may be given a temporary sibling name).
#include <array>
#include <string>
#include <vector>

namespace mtfn::itkbridge {

/// A 2D or 3D scalar image exactly as ITK reports it: LPS physical space (mm), value
/// of index (i, j, k) at origin + direction * diag(spacing) * (i, j, k).
struct RawImage {
  int dimensions = 3;                                         ///< as stored in the file: 2 or 3
  std::array<int, 3> size{0, 0, 0};                           ///< samples along i, j, k (k = 1 when 2D)
  std::array<double, 3> spacing{1, 1, 1};                     ///< mm
  std::array<double, 3> origin{0, 0, 0};                      ///< mm, LPS
  std::array<double, 9> direction{1, 0, 0, 0, 1, 0, 0, 0, 1}; ///< row-major 3x3; column c = axis c
  std::vector<float> values;                                  ///< i fastest, then j, then k
};

enum class FileFormat { Nrrd, MetaImage, Nifti };
enum class DiskScalar { UInt8, UInt16, Int16, Float32 };

/// Read one file of any scalar component type into float. Refuses vector/colour pixels,
/// more than 3 dimensions (unless the extra ones have size 1), fewer than 2, and empty
/// grids; geometry is returned unvalidated (the caller applies volumeProblem).
RawImage readImageFile(const std::string& path, FileFormat format);

/// Write one file. For the integer scalars the values must already be integral and in
/// range (the caller checks; this side only casts). `compress` applies to NRRD and
/// MetaImage; NIfTI compression follows the file name (.nii.gz).
void writeImageFile(const RawImage& image, const std::string& path, FileFormat format, DiskScalar onDisk,
                    bool compress);

/// Read the single DICOM series in `folder` (not recursive), slices sorted by position
/// along the slice normal, rescale slope/intercept applied. Refuses folders with no or
/// several series, unevenly spaced or coincident slices and tilted (sheared) stacks.
RawImage readDicomSeries(const std::string& folder);

/// Write a 3D image as a CT series of Int16 slices `slice0000.dcm`... into an existing
/// empty folder. The direction must be right-handed (the slice normal of DICOM is
/// row × column); values must be integral and within Int16 (the caller checks).
void writeDicomSeries(const RawImage& volume, const std::string& folder);

} // namespace mtfn::itkbridge
