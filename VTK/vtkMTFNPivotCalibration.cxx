#include "vtkMTFNPivotCalibration.h"

#include "vtkMTFNConvert.h"
#include "vtkMTFNErrorGuard.h"

#include "Calibration/PivotCalibration.h"

#include <vtkDoubleArray.h>
#include <vtkIntArray.h>
#include <vtkMatrix4x4.h>
#include <vtkObjectFactory.h>

vtkStandardNewMacro(vtkMTFNPivotCalibration);

struct vtkMTFNPivotCalibration::Internals {
  std::vector<mtfn::Mat4> poses;
  mtfn::PivotCalibrationResult result;
};

vtkMTFNPivotCalibration::vtkMTFNPivotCalibration() : TipToTool(vtkMatrix4x4::New()), Internal(new Internals) {}
vtkMTFNPivotCalibration::~vtkMTFNPivotCalibration() { this->TipToTool->Delete(); }

void vtkMTFNPivotCalibration::PrintSelf(ostream& os, vtkIndent indent) {
  this->Superclass::PrintSelf(os, indent);
  os << indent << "NumberOfPoses: " << this->Internal->poses.size() << "\n";
  os << indent << "TipInTool: " << this->TipInTool[0] << ", " << this->TipInTool[1] << ", " << this->TipInTool[2]
     << "\n";
  os << indent << "RMSErrorMm: " << this->RMSErrorMm << "\n";
}

bool vtkMTFNPivotCalibration::AddToolToTracker(vtkMatrix4x4* toolToTracker) {
  this->ClearLastError();
  return mtfnvtk::guard(MTFN_RECORDER, [&] {
    this->Internal->poses.push_back(mtfnvtk::toMat4(
        toolToTracker, ("AddToolToTracker: pose " + std::to_string(this->Internal->poses.size())).c_str()));
  });
}

void vtkMTFNPivotCalibration::RemoveAllPoses() { this->Internal->poses.clear(); }

int vtkMTFNPivotCalibration::GetNumberOfPoses() { return static_cast<int>(this->Internal->poses.size()); }

bool vtkMTFNPivotCalibration::Calibrate() {
  this->ClearLastError();
  return mtfnvtk::guard(MTFN_RECORDER, [&] {
    mtfn::PivotCalibrationOptions o;
    o.minPoses = this->MinimumNumberOfPoses;
    o.minRotationSpreadDeg = this->MinimumRotationSpreadDeg;
    o.maxRmsErrorMm = this->MaximumRMSErrorMm;
    o.removeOutliers = this->RemoveOutliers;
    mtfn::PivotCalibrationResult r = mtfn::calibratePivot(this->Internal->poses, o);
    for (int i = 0; i < 3; ++i) {
      this->TipInTool[i] = r.tipInTool[i];
      this->PivotInTracker[i] = r.pivotInTracker[i];
    }
    mtfnvtk::fromMat4(r.tipToTool, this->TipToTool);
    this->RMSErrorMm = r.rmsErrorMm;
    this->MeanErrorMm = r.meanErrorMm;
    this->MaxErrorMm = r.maxErrorMm;
    this->RotationSpreadDeg = r.rotationSpreadDeg;
    this->PosesUsed = r.posesUsed;
    this->Internal->result = std::move(r);
    this->Modified();
  });
}

void vtkMTFNPivotCalibration::GetResiduals(vtkDoubleArray* out) {
  if (!out) return;
  const auto& r = this->Internal->result.residualsMm;
  out->SetNumberOfComponents(1);
  out->SetNumberOfTuples(static_cast<vtkIdType>(r.size()));
  for (size_t i = 0; i < r.size(); ++i) out->SetValue(static_cast<vtkIdType>(i), r[i]);
}

void vtkMTFNPivotCalibration::GetOutliers(vtkIntArray* out) {
  if (!out) return;
  const auto& o = this->Internal->result.outliers;
  out->SetNumberOfComponents(1);
  out->SetNumberOfTuples(static_cast<vtkIdType>(o.size()));
  for (size_t i = 0; i < o.size(); ++i) out->SetValue(static_cast<vtkIdType>(i), o[i]);
}
