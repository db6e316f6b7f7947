#include "Geometry/CArmPose.h"

#include <algorithm>
#include <cmath>

namespace mtfn {

Mat4 sourceToLPSFromAngles(double primary, double secondary, double sod, const Vec3& isocentre) {
  // AP source axes in LPS: x = right (-L), y = feet (-S), z = anterior (-P).
  Mat3 ap;
  ap.col(0) = Vec3(-1, 0, 0);
  ap.col(1) = Vec3(0, 0, -1);
  ap.col(2) = Vec3(0, -1, 0);
  // LAO: rotation about the head-feet axis (LPS z) taking the detector (anterior, -y)
  // toward +x (left). CRA: rotation about the rotated left-right axis taking the detector
  // toward +z (head); with the rotated x axis a, that is a rotation by -secondary about a,
  // equal to Rz(primary) Rx(-secondary) (conjugation).
  const Mat3 R =
      (Eigen::AngleAxisd(primary, Vec3::UnitZ()) * Eigen::AngleAxisd(-secondary, Vec3::UnitX())).toRotationMatrix() *
      ap;
  const Vec3 source = isocentre - sod * R.col(2);
  return makeRigid(R, source);
}

GantryAngles anglesFromSourceToLPS(const Mat3& R) {
  // The principal ray z_Source = Rz(p) Rx(-s) e_AP, with e_AP = (0, -1, 0) (anterior):
  // Rx(-s) e_AP = (0, -cos s, sin s), then Rz(p): (sin p cos s, -cos p cos s, sin s).
  const Vec3 z = R.col(2);
  GantryAngles a;
  a.secondary = std::asin(std::clamp(z.z(), -1.0, 1.0));
  a.primary = std::atan2(z.x(), -z.y());
  return a;
}

Mat4 fgToLPSNominal(const Vec3& originLPS) {
  Mat3 R;
  R.col(0) = Vec3(1, 0, 0);  // left
  R.col(1) = Vec3(0, 0, 1);  // head
  R.col(2) = Vec3(0, -1, 0); // anterior
  return makeRigid(R, originLPS);
}

} // namespace mtfn
