#pragma once
// Paints analytic shapes into a volume, later shapes over earlier ones (painter's order),
// with partial-volume edges: a voxel crossed by the surface gets
// v = (1 - f) v_old + f HU, f the fraction of s^3 regular sub-samples inside the shape.
#include "Phantom/Shapes.h"
#include "Volume/Volume.h"

namespace mtfn::phantom {

class Voxelizer {
public:
  /// `supersampling` sub-samples per axis for edge voxels; threads 0 = all cores.
  Voxelizer(VolumeF& volume, int supersampling, int threads);
  void paint(const Shape& shape, float hu);

private:
  VolumeF& vol_;
  int ss_;
  int threads_;
  Mat4 indexToPhysical_;
  double halfDiagonal_;          ///< mm: a voxel lies wholly on one side when |bound| exceeds it
  std::vector<Vec3> subOffsets_; ///< physical offsets of the sub-samples from the voxel centre
};

} // namespace mtfn::phantom
