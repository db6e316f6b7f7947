#pragma once
// Digital phantoms as CT volumes (HU) with partial-volume edges: each voxel that a
// surface crosses is supersampled. Shapes are defined analytically (Phantom/Shapes.h),
// so tests know the exact geometry (sphere centres, wire paths) they measure against.
#include "Case/CaseData.h"
#include "Volume/Volume.h"

namespace mtfn {

/// Voxel grid of a phantom: size (voxels), spacing (mm). The grid is centred on the
/// phantom's own centre with identity direction unless a direction is given.
struct PhantomGrid {
  std::array<int, 3> size{128, 128, 128};
  Vec3 spacing{1, 1, 1};
  Mat3 direction = Mat3::Identity();
  int supersampling = 4; ///< sub-samples per axis in edge voxels (1 = none)
  int threads = 0;       ///< 0 = all cores
};

/// (a) The mounting frame: acrylic top plate, FG slab with coil traces, aluminium spheres.
/// Patient/CT space = FG space (identity), so fiducial centres are in CT mm.
VolumeF generateFramePhantom(const FrameDefinition& frame, const PhantomGrid& grid);

/// (b) The pyramid phantom (acetal spheres on a stepped body), standing on the frame's
/// plates when `frame` is given (as in the calibration CT), in FG space.
VolumeF generatePyramidPhantom(const PyramidDefinition& pyramid, const FrameDefinition* frame, const PhantomGrid& grid);

/// (c) Endoleak-like torso: body, spine with vertebrae, aorta with contrast, a wire stent,
/// an aneurysm sac. LPS: x left, y posterior, z head; centred on the grid.
struct TorsoPhantomInfo {
  std::vector<Vec3> stentCrossings; ///< wire crossing points (mm, LPS): registration targets
  std::vector<Vec3> boneTargets;    ///< vertebral body centres (mm, LPS)
};
VolumeF generateTorsoPhantom(const PhantomGrid& grid, TorsoPhantomInfo* info = nullptr);

/// The torso's anatomy version, raised when it changes (2: the irregular spine), so stored
/// results (experiment CSV rows) of another anatomy are told apart.
constexpr int kTorsoPhantomVersion = 2;

} // namespace mtfn
