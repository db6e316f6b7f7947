#pragma once
// Target points for evaluation (mTRE, mPD): points inside solid bone of a CT that the
// image sees, spread out by farthest-point sampling so they cover the view.
#include "Geometry/CArmCamera.h"
#include "Volume/Volume.h"

#include <cstdint>
#include <vector>

namespace mtfn {

/// Whether the point p (Patient LPS, mm) lies in front of the source and projects inside
/// the image with a margin of `margin` of its width and height on every side.
bool projectsInsideView(const CArmCamera& camera, const Mat4& patientToSource, const Vec3& p, double margin = 0.05);

/// Up to `count` points (Patient LPS, mm) at voxel centres whose HU and whose six
/// neighbours 2 mm away are >= minHU, projecting inside the image with a 5% margin for
/// the pose T_Patient^Source. Deterministic for a given seed. May return fewer points
/// (none when the CT holds no such bone).
std::vector<Vec3> sampleBoneTargets(const VolumeF& ctHU, const CArmCamera& camera, const Mat4& patientToSource,
                                    int count = 20, double minHU = 300, std::uint64_t seed = 1);

} // namespace mtfn
