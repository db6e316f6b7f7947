#pragma once
// CT volumes from and to files through ITK: NRRD (.nrrd/.nhdr), MetaImage (.mha/.mhd),
// NIfTI (.nii/.nii.gz) and DICOM series (a folder). LPS physical geometry (origin,
// spacing, direction) is kept exactly as ITK reports it. Errors throw InputError naming
// the path and what is wrong.
#include "Volume/Volume.h"

#include <string>

namespace mtfn {

enum class VoxelType { Int16, Float32 };

/// Read any supported volume; voxel values converted to float (exact for integer files
/// whose values fit in 24 bits, as every CT does).
VolumeF readVolume(const std::string& path);

/// Write a volume; the format follows the extension. Int16 requires integral values within
/// [-32768, 32767] (InputError otherwise, never a silent clamp). Written to a temporary
/// name in the same folder, then renamed.
void writeVolume(const VolumeF& volume, const std::string& path, VoxelType onDisk = VoxelType::Float32,
                 bool compress = true);

} // namespace mtfn
