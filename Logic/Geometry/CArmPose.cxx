#include "Geometry/CArmPose.h"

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

Mat4 fgToLPSNominal(const Vec3& originLPS) {
  Mat3 R;
  R.col(0) = Vec3(1, 0, 0);  // left
  R.col(1) = Vec3(0, 0, 1);  // head
  R.col(2) = Vec3(0, -1, 0); // anterior
  return makeRigid(R, originLPS);
}

} // namespace mtfn
