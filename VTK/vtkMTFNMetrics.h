#pragma once
// Registration error metrics on target points (Patient, mm), the truth and the estimate
// T_Patient^Source (Docs/Registration.md): mTRE (3D), mPD (in the detector plane, mm at
// z = SID), mRPD (true target to the ray through the registered projection), and the C-arm
// pose errors between two T_FG^Source (rotation angle deg, translation mm). On invalid input
// (no targets, a non-rigid pose, a target behind the source) a method returns NaN and keeps
// the error (the Python package raises it).
#include "vtkMTFNModule.h"
#include "vtkMTFNObject.h"

class vtkMatrix4x4;
class vtkPoints;
class vtkMTFNCArmCamera;

class VTKMTFN_EXPORT vtkMTFNMetrics : public vtkMTFNObject {
public:
  static vtkMTFNMetrics* New();
  vtkTypeMacro(vtkMTFNMetrics, vtkMTFNObject);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  /// Target points (Patient, mm).
  virtual void SetTargets(vtkPoints* targets);
  vtkGetObjectMacro(Targets, vtkPoints);
  /// The camera, for mPD.
  virtual void SetCamera(vtkMTFNCArmCamera* camera);
  vtkGetObjectMacro(Camera, vtkMTFNCArmCamera);

  double MeanTargetRegistrationError(vtkMatrix4x4* truthPatientToSource, vtkMatrix4x4* estimatePatientToSource);
  double MeanProjectionDistance(vtkMatrix4x4* truthPatientToSource, vtkMatrix4x4* estimatePatientToSource);
  double MeanReprojectionDistance(vtkMatrix4x4* truthPatientToSource, vtkMatrix4x4* estimatePatientToSource);
  double RotationErrorDeg(vtkMatrix4x4* truthFGToSource, vtkMatrix4x4* estimateFGToSource);
  double TranslationErrorMm(vtkMatrix4x4* truthFGToSource, vtkMatrix4x4* estimateFGToSource);

protected:
  vtkMTFNMetrics() = default;
  ~vtkMTFNMetrics() override;

  vtkPoints* Targets = nullptr;
  vtkMTFNCArmCamera* Camera = nullptr;

private:
  vtkMTFNMetrics(const vtkMTFNMetrics&) = delete;
  void operator=(const vtkMTFNMetrics&) = delete;
};
