// ITK side of ITKLandmarkReference.h. ITK transforms map fixed-space points to the moving
// space, so `from` are the fixed landmarks and `to` the moving ones; the test checks that
// direction on exact data before comparing.
#include "ITKLandmarkReference.h"

#include <itkLandmarkBasedTransformInitializer.h>
#include <itkVersorRigid3DTransform.h>

namespace mtfn::test {

bool itkLandmarkRigid(const double* from, const double* to, int n, double R[9], double t[3]) {
  using Transform = itk::VersorRigid3DTransform<double>;
  using Initializer = itk::LandmarkBasedTransformInitializer<Transform>;
  try {
    Initializer::LandmarkPointContainer fixedPts, movingPts;
    for (int i = 0; i < n; ++i) {
      Initializer::LandmarkPointType f, m;
      for (int k = 0; k < 3; ++k) {
        f[k] = from[3 * i + k];
        m[k] = to[3 * i + k];
      }
      fixedPts.push_back(f);
      movingPts.push_back(m);
    }
    auto transform = Transform::New();
    transform->SetIdentity();
    auto init = Initializer::New();
    init->SetFixedLandmarks(fixedPts);
    init->SetMovingLandmarks(movingPts);
    init->SetTransform(transform);
    init->InitializeTransform();
    const auto M = transform->GetMatrix();
    const auto off = transform->GetOffset();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) R[3 * r + c] = M(r, c);
      t[r] = off[r];
    }
    return true;
  } catch (const itk::ExceptionObject&) { return false; }
}

} // namespace mtfn::test
