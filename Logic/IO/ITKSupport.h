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
  /// The last sample still holds the fill pattern: the reader may have stopped short.
  bool tailUntouched = false;
};

/// Read the IO region already set on `io` (`count` samples) of any scalar component
/// type. The buffer is first filled with the byte `fill`: MetaIO reports a short data
/// read only on the console and leaves the rest of the buffer as it was, so a caller
/// that sees `tailUntouched` reads again with another pattern to tell a truncated file
/// from a value that happens to equal the pattern.
FloatSamples readScalarsAsFloat(itk::ImageIOBase& io, size_t count, unsigned char fill);

/// Why the voxel data of a NIfTI-1/2 file (.nii, or .nii.gz) is shorter than its header
/// declares (vox_offset + voxels x bitpix), or "" when complete or not a NIfTI header.
/// NIfTI's reader fills a short read with zeros without any error, hence this check.
std::string niftiDataProblem(const std::string& path);

/// ITK's exception description on one line, without the "ITK ERROR: Class(0x...):" prefix.
std::string describe(const itk::ExceptionObject& e);

} // namespace mtfn::itkbridge
