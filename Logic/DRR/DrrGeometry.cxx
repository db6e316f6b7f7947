#include "DRR/DrrGeometry.h"

#include "Core/Error.h"

#include <sstream>

namespace mtfn {

void checkDrrInputs(const char* who, const AttenuationVolume& volume, const CArmCamera& camera,
                    const Mat4& patientToSource, const cv::Mat& mask) {
  const std::string pre = std::string(who) + ": ";
  if (volume.empty()) throw InputError(pre + "the attenuation volume has no voxels");
  if (camera.width() <= 0 || camera.height() <= 0)
    throw InputError(pre + "the detector has no pixels (" + std::to_string(camera.width()) + "x" +
                     std::to_string(camera.height()) + ")");
  const std::string rigid = rigidTransformProblem(patientToSource);
  if (!rigid.empty()) throw InputError(pre + "the pose T_Patient^Source is not rigid: " + rigid);
  if (!mask.empty() && (mask.type() != CV_8UC1 || mask.cols != camera.width() || mask.rows != camera.height())) {
    std::ostringstream s;
    s << pre << "the detector mask must be CV_8UC1 of " << camera.width() << "x" << camera.height() << " px, got type "
      << mask.type() << " of " << mask.cols << "x" << mask.rows;
    throw InputError(s.str());
  }
  // The focal spot must lie outside the voxel-boundary box: inside it, part of the volume
  // would be behind the source and the DRR would not be a projection of the whole CT.
  const Vec3 src = volume.continuousIndex(transformPoint(invertRigid(patientToSource), Vec3::Zero()));
  bool inside = true;
  for (int a = 0; a < 3; ++a) inside = inside && src[a] > -0.5 && src[a] < volume.size()[a] - 0.5;
  if (inside) {
    std::ostringstream s;
    s << pre << "the focal spot lies inside the volume (continuous index " << src.transpose() << " of a "
      << volume.size()[0] << "x" << volume.size()[1] << "x" << volume.size()[2]
      << " grid); the source must be outside the CT";
    throw InputError(s.str());
  }
}

DrrRays makeDrrRays(const AttenuationVolume& volume, const CArmCamera& camera, const Mat4& patientToSource) {
  const Mat4 sourceToPatient = invertRigid(patientToSource);
  const Mat3 R = sourceToPatient.topLeftCorner<3, 3>();
  DrrRays rays;
  rays.source = volume.continuousIndex(sourceToPatient.topRightCorner<3, 1>());
  const Vec2 s = camera.pixelSpacing(), c = camera.principalPoint();
  Mat3 M;
  M << s.x(), 0.0, -c.x() * s.x(), 0.0, s.y(), -c.y() * s.y(), 0.0, 0.0, camera.sid();
  rays.pixelToSource = M;
  // Index-space direction = diag(1/spacing) D^T R_Source->Patient (Source vector).
  rays.pixelToIndex = volume.spacing().cwiseInverse().asDiagonal() * volume.direction().transpose() * R * M;
  return rays;
}

bool clipToBox(const Vec3& p, const Vec3& d, const Vec3& lo, const Vec3& hi, double& t0, double& t1) {
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0.0) {
      if (p[a] < lo[a] || p[a] > hi[a]) return false;
      continue;
    }
    const double inv = 1.0 / d[a];
    double ta = (lo[a] - p[a]) * inv, tb = (hi[a] - p[a]) * inv;
    if (ta > tb) std::swap(ta, tb);
    if (ta > t0) t0 = ta;
    if (tb < t1) t1 = tb;
  }
  return t1 > t0;
}

} // namespace mtfn
