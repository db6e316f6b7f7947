#pragma once
// Independent reference for the paired-point fit (Docs/Algorithms.md oracle 1.d): ITK's
// itk::LandmarkBasedTransformInitializer with a VersorRigid3DTransform (Horn's
// quaternion method). Plain types only: the ITK side lives in ITKLandmarkReferenceITK.cxx,
// compiled apart because ITK bundles its own Eigen (Docs/Dependencies.md).
namespace mtfn::test {

/// Rigid transform (row-major R, t) that maps `from[i]` onto `to[i]` in the least-squares
/// sense, x_to ~ R x_from + t; points are n x 3 row-major (mm). False when ITK fails.
bool itkLandmarkRigid(const double* from, const double* to, int n, double R[9], double t[3]);

} // namespace mtfn::test
