#pragma once
// CT volumes from and to files through ITK: NRRD (.nrrd/.nhdr), MetaImage (.mha/.mhd),
// NIfTI (.nii/.nii.gz) and DICOM series (a folder). LPS physical geometry (origin,
// spacing, direction) is kept exactly as ITK reports it. Errors throw InputError naming
// the path and what is wrong.
// Formats are chosen by extension (case-insensitive); a folder is a DICOM series.
#include "Volume/Volume.h"

#include <string>

namespace mtfn {

enum class VoxelType { Int16, Float32 };

/// Read any supported volume; voxel values converted to float (exact for integer files
/// whose values fit in 24 bits, as every CT does).
VolumeF readVolume(const std::string& path);

/// Write a volume; the format follows the extension. Int16 requires integral values within
/// [-32768, 32767] (InputError otherwise, never a silent clamp). Written to a temporary
/// name in the same folder, read back (ITK's writers do not report a full disk), then renamed
/// (.mhd/.nhdr: data file first, header last).
/// `compress` (lossless) applies to NRRD and MetaImage; NIfTI follows the name
/// (.nii.gz compressed, .nii not). Geometry is validated with volumeProblem first.
void writeVolume(const VolumeF& volume, const std::string& path, VoxelType onDisk = VoxelType::Float32,
                 bool compress = true);

/// Write a volume as a DICOM CT series into `folder`, one Int16 slice per file
/// (slice0000.dcm, ...), for cases whose CT is a DICOM folder and for tests of that
/// path. The folder must not exist or be empty; the series is written to a temporary
/// sibling folder, then renamed into place. Values must be integral HU within Int16
/// (InputError otherwise). A left-handed direction is stored with the k axis reversed
/// (same voxels at the same LPS positions): a DICOM slice normal is row x column.
void writeDicomSeries(const VolumeF& volume, const std::string& folder);

} // namespace mtfn
