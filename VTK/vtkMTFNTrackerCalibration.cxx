#include "vtkMTFNTrackerCalibration.h"

#include "vtkMTFNConvert.h"
#include "vtkMTFNErrorGuard.h"

#include "Calibration/TrackerCalibration.h"

#include <vtkDoubleArray.h>
#include <vtkIntArray.h>
#include <vtkMatrix4x4.h>
#include <vtkObjectFactory.h>
#include <vtkPoints.h>
#include <vtkStringArray.h>

vtkStandardNewMacro(vtkMTFNTrackerCalibration);
vtkCxxSetObjectMacro(vtkMTFNTrackerCalibration, TrackerPoints, vtkPoints);
vtkCxxSetObjectMacro(vtkMTFNTrackerCalibration, FGPoints, vtkPoints);
vtkCxxSetObjectMacro(vtkMTFNTrackerCalibration, PointIds, vtkIntArray);

struct vtkMTFNTrackerCalibration::Internals {
  mtfn::TrackerCalibrationResult result;
};

vtkMTFNTrackerCalibration::vtkMTFNTrackerCalibration() : TrackerToFG(vtkMatrix4x4::New()), Internal(new Internals) {}

vtkMTFNTrackerCalibration::~vtkMTFNTrackerCalibration() {
  this->SetTrackerPoints(nullptr);
  this->SetFGPoints(nullptr);
  this->SetPointIds(nullptr);
  this->TrackerToFG->Delete();
}

void vtkMTFNTrackerCalibration::PrintSelf(ostream& os, vtkIndent indent) {
  this->Superclass::PrintSelf(os, indent);
  os << indent << "FREMm: " << this->FREMm << "\n";
  os << indent << "LeaveOneOutTREMm: " << this->LeaveOneOutTREMm << "\n";
}

bool vtkMTFNTrackerCalibration::Calibrate() {
  this->ClearLastError();
  return mtfnvtk::guard(MTFN_RECORDER, [&] {
    const auto mt = mtfnvtk::toPoints(this->TrackerPoints, "vtkMTFNTrackerCalibration: TrackerPoints");
    const auto fg = mtfnvtk::toPoints(this->FGPoints, "vtkMTFNTrackerCalibration: FGPoints");
    std::vector<int> ids;
    if (this->PointIds) {
      for (vtkIdType i = 0; i < this->PointIds->GetNumberOfTuples(); ++i) ids.push_back(this->PointIds->GetValue(i));
      if (ids.size() != mt.size())
        throw mtfn::InputError("vtkMTFNTrackerCalibration: " + std::to_string(ids.size()) + " ids for " +
                               std::to_string(mt.size()) + " points");
    } else {
      for (size_t i = 0; i < mt.size(); ++i) ids.push_back(static_cast<int>(i));
    }
    mtfn::TrackerCalibrationOptions options;
    options.distanceToleranceMm = this->DistanceToleranceMm;
    options.maxFreMm = this->MaxFREMm;
    mtfn::TrackerCalibrationResult r = mtfn::calibrateTracker(mt, fg, ids, options);
    mtfnvtk::fromMat4(r.trackerToFG, this->TrackerToFG);
    this->FREMm = r.fit.freMm;
    this->LeaveOneOutTREMm = r.fit.treLeaveOneOutRmsMm;
    this->MaxDistanceDisagreementMm = r.distances.maxDisagreementMm;
    this->Internal->result = std::move(r);
    this->Modified();
  });
}

void vtkMTFNTrackerCalibration::GetResiduals(vtkDoubleArray* out) {
  if (!out) return;
  const auto& r = this->Internal->result.fit.residualsMm;
  out->SetNumberOfComponents(1);
  out->SetNumberOfTuples(static_cast<vtkIdType>(r.size()));
  for (size_t i = 0; i < r.size(); ++i) out->SetValue(static_cast<vtkIdType>(i), r[i]);
}

void vtkMTFNTrackerCalibration::GetFlags(vtkStringArray* out) {
  if (!out) return;
  const auto& f = this->Internal->result.flags;
  out->SetNumberOfValues(static_cast<vtkIdType>(f.size()));
  for (size_t i = 0; i < f.size(); ++i) out->SetValue(static_cast<vtkIdType>(i), f[i]);
}
