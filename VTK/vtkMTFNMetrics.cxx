#include "vtkMTFNMetrics.h"

#include "vtkMTFNCArmCamera.h"
#include "vtkMTFNConvert.h"
#include "vtkMTFNErrorGuard.h"

#include "Registration/Metrics.h"

#include <vtkMatrix4x4.h>
#include <vtkObjectFactory.h>
#include <vtkPoints.h>

#include <limits>

vtkStandardNewMacro(vtkMTFNMetrics);
vtkCxxSetObjectMacro(vtkMTFNMetrics, Targets, vtkPoints);
vtkCxxSetObjectMacro(vtkMTFNMetrics, Camera, vtkMTFNCArmCamera);

vtkMTFNMetrics::~vtkMTFNMetrics() {
  this->SetTargets(nullptr);
  this->SetCamera(nullptr);
}

void vtkMTFNMetrics::PrintSelf(ostream& os, vtkIndent indent) {
  this->Superclass::PrintSelf(os, indent);
  os << indent << "Targets: " << this->Targets << "\n";
  os << indent << "Camera: " << this->Camera << "\n";
}

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}

double vtkMTFNMetrics::MeanTargetRegistrationError(vtkMatrix4x4* truth, vtkMatrix4x4* estimate) {
  this->ClearLastError();
  double v = kNaN;
  mtfnvtk::guard(MTFN_RECORDER, [&] {
    v = mtfn::meanTargetRegistrationError(mtfnvtk::toPoints(this->Targets, "mTRE: Targets"),
                                          mtfnvtk::toMat4(truth, "mTRE: truth"),
                                          mtfnvtk::toMat4(estimate, "mTRE: estimate"));
  });
  return v;
}

double vtkMTFNMetrics::MeanProjectionDistance(vtkMatrix4x4* truth, vtkMatrix4x4* estimate) {
  this->ClearLastError();
  double v = kNaN;
  mtfnvtk::guard(MTFN_RECORDER, [&] {
    v = mtfn::meanProjectionDistance(mtfnvtk::toPoints(this->Targets, "mPD: Targets"),
                                     mtfnvtk::toMat4(truth, "mPD: truth"), mtfnvtk::toMat4(estimate, "mPD: estimate"),
                                     mtfnvtk::toCamera(this->Camera, "mPD: Camera"));
  });
  return v;
}

double vtkMTFNMetrics::MeanReprojectionDistance(vtkMatrix4x4* truth, vtkMatrix4x4* estimate) {
  this->ClearLastError();
  double v = kNaN;
  mtfnvtk::guard(MTFN_RECORDER, [&] {
    v = mtfn::meanReprojectionDistance(mtfnvtk::toPoints(this->Targets, "mRPD: Targets"),
                                       mtfnvtk::toMat4(truth, "mRPD: truth"),
                                       mtfnvtk::toMat4(estimate, "mRPD: estimate"));
  });
  return v;
}

double vtkMTFNMetrics::RotationErrorDeg(vtkMatrix4x4* truth, vtkMatrix4x4* estimate) {
  this->ClearLastError();
  double v = kNaN;
  mtfnvtk::guard(MTFN_RECORDER, [&] {
    v = mtfn::rotationErrorDeg(mtfnvtk::toMat4(truth, "RotationErrorDeg: truth"),
                               mtfnvtk::toMat4(estimate, "RotationErrorDeg: estimate"));
  });
  return v;
}

double vtkMTFNMetrics::TranslationErrorMm(vtkMatrix4x4* truth, vtkMatrix4x4* estimate) {
  this->ClearLastError();
  double v = kNaN;
  mtfnvtk::guard(MTFN_RECORDER, [&] {
    v = mtfn::translationErrorMm(mtfnvtk::toMat4(truth, "TranslationErrorMm: truth"),
                                 mtfnvtk::toMat4(estimate, "TranslationErrorMm: estimate"));
  });
  return v;
}
