#pragma once
// Helpers shared by the ITK translation units. This header includes ITK: include it
// only from *ITK.cxx files, never from code that sees Eigen (Docs/Dependencies.md).
#include <itkImageIOBase.h>
#include <itkMacro.h>

#include <cstddef>
#include <string>
#include <vector>

namespace mtfn::itkbridge {

/// Samples read through an ImageIO, converted to float (exact for integers up to 2^24,
/// as every CT value is).
struct FloatSamples {
  std::vector<float> values;
  /// The buffer's last byte still holds the fill pattern: the reader may have stopped short.
  bool tailUntouched = false;
};

/// Read the IO region already set on `io` (`count` samples) of any scalar component
/// type. The buffer is first filled with the byte `fill`: MetaIO reports a short data
/// read only on the console and leaves the rest of the buffer as it was, so a caller
/// that sees `tailUntouched` reads again with another pattern to tell a truncated file
/// from a value that happens to equal the pattern.
FloatSamples readScalarsAsFloat(itk::ImageIOBase& io, size_t count, unsigned char fill);

/// Why a NIfTI-1/2 file (.nii, or .nii.gz) cannot be read right, or "" when it looks sane or
/// is not a NIfTI header: a pixdim that is not a positive number (nifti1_io takes it for
/// 1 mm), a non-finite or singular sform or qform (ITK aborts on it), voxel data shorter than
/// the header declares (vox_offset + voxels x bitpix: the reader zero-fills without an error).
/// Called before ITK opens the file.
std::string niftiDataProblem(const std::string& path);

/// Why a MetaImage file (.mha, or .mhd with its data file) cannot be right, or "" when its
/// header looks sane: NDims outside 1..16 (MetaIO loops for ever on a negative one), a
/// negative DimSize, or less data than the header declares (voxels x channels x element size,
/// or CompressedDataSize), or a zlib stream that does not inflate to the voxels. MetaIO reports
/// these only on the console and may hand back a buffer partly filled with garbage, hence
/// this check.
std::string metaImageProblem(const std::string& path);

/// Why a NRRD header cannot describe a volume, or "": a "none" among its space directions
/// (ITK would take that axis for 1 mm along an invented direction).
std::string nrrdProblem(const std::string& path);

/// ITK's exception description on one line, without the "ITK ERROR: Class(0x...):" prefix.
std::string describe(const itk::ExceptionObject& e);

} // namespace mtfn::itkbridge
