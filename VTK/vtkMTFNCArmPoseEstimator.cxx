#include "vtkMTFNCArmPoseEstimator.h"

#include "vtkMTFNCArmCamera.h"
#include "vtkMTFNConvert.h"
#include "vtkMTFNErrorGuard.h"
#include "vtkMTFNFrameDefinition.h"

#include "Pose/CArmPoseEstimator.h"

#include <vtkImageData.h>
#include <vtkIntArray.h>
#include <vtkMatrix4x4.h>
#include <vtkObjectFactory.h>
#include <vtkPoints.h>
#include <vtkStringArray.h>

#include <algorithm>

vtkStandardNewMacro(vtkMTFNCArmPoseEstimator);
vtkCxxSetObjectMacro(vtkMTFNCArmPoseEstimator, InputImage, vtkImageData);
vtkCxxSetObjectMacro(vtkMTFNCArmPoseEstimator, Camera, vtkMTFNCArmCamera);
vtkCxxSetObjectMacro(vtkMTFNCArmPoseEstimator, Frame, vtkMTFNFrameDefinition);
vtkCxxSetObjectMacro(vtkMTFNCArmPoseEstimator, PriorFGToSource, vtkMatrix4x4);

struct vtkMTFNCArmPoseEstimator::Internals {
  mtfn::CArmPoseEstimate estimate;
};

vtkMTFNCArmPoseEstimator::vtkMTFNCArmPoseEstimator()
    : FGToSource(vtkMatrix4x4::New()), ProjectionMatrix(vtkMatrix4x4::New()), Internal(new Internals) {}

vtkMTFNCArmPoseEstimator::~vtkMTFNCArmPoseEstimator() {
  this->SetInputImage(nullptr);
  this->SetCamera(nullptr);
  this->SetFrame(nullptr);
  this->SetPriorFGToSource(nullptr);
  this->FGToSource->Delete();
  this->ProjectionMatrix->Delete();
}

void vtkMTFNCArmPoseEstimator::PrintSelf(ostream& os, vtkIndent indent) {
  this->Superclass::PrintSelf(os, indent);
  os << indent << "MatchedFiducials: " << this->Internal->estimate.fiducialIds.size() << "\n";
  os << indent << "ReprojectionRMSPx: " << this->ReprojectionRMSPx << "\n";
  os << indent << "PnPRMSPx: " << this->PnPRMSPx << "\n";
  os << indent << "HasDLT: " << this->HasDLT << "\n";
}

bool vtkMTFNCArmPoseEstimator::Estimate() {
  this->ClearLastError();
  return mtfnvtk::guard(MTFN_RECORDER, [&] {
    const cv::Mat image = mtfnvtk::toImage(this->InputImage, "vtkMTFNCArmPoseEstimator: InputImage");
    const mtfn::CArmCamera camera = mtfnvtk::toCamera(this->Camera, "vtkMTFNCArmPoseEstimator: Camera");
    if (!this->Frame) throw mtfn::InputError("vtkMTFNCArmPoseEstimator: no Frame given");
    mtfn::CArmPoseOptions options;
    options.threads = this->NumberOfThreads;
    if (this->PriorFGToSource)
      options.priorFGToSource = mtfnvtk::toMat4(this->PriorFGToSource, "vtkMTFNCArmPoseEstimator: PriorFGToSource");
    mtfn::CArmPoseEstimate e = mtfn::estimateCArmPose(image, camera, this->Frame->GetDefinition(), options);
    mtfnvtk::fromMat4(e.FGToSource, this->FGToSource);
    mtfnvtk::fromMat34(e.projection(camera), this->ProjectionMatrix);
    this->HasDLT = e.dlt.has_value();
    this->ReprojectionRMSPx = e.dlt ? e.dlt->rmsPx : e.pnpRmsPx;
    this->PnPRMSPx = e.pnpRmsPx;
    this->DLTSID = e.dlt ? e.dltSid : 0.0;
    this->Internal->estimate = std::move(e);
    this->Modified();
  });
}

int vtkMTFNCArmPoseEstimator::GetNumberOfMatchedFiducials() {
  return static_cast<int>(this->Internal->estimate.fiducialIds.size());
}

int vtkMTFNCArmPoseEstimator::GetNumberOfDetections() {
  return static_cast<int>(this->Internal->estimate.detections.size());
}

void vtkMTFNCArmPoseEstimator::GetMatchedFiducialIds(vtkIntArray* out) {
  if (!out) return;
  out->SetNumberOfComponents(1);
  out->SetNumberOfTuples(static_cast<vtkIdType>(this->Internal->estimate.fiducialIds.size()));
  for (size_t i = 0; i < this->Internal->estimate.fiducialIds.size(); ++i)
    out->SetValue(static_cast<vtkIdType>(i), this->Internal->estimate.fiducialIds[i]);
}

void vtkMTFNCArmPoseEstimator::GetMatchedPoints(vtkPoints* out) {
  if (!out) return;
  std::vector<mtfn::Vec3> p;
  for (const mtfn::Vec2& uv : this->Internal->estimate.uv) p.emplace_back(uv.x(), uv.y(), 0.0);
  mtfnvtk::fromPoints(p, out);
}

namespace {
void toStrings(const std::vector<std::string>& s, vtkStringArray* out) {
  if (!out) return;
  out->SetNumberOfValues(static_cast<vtkIdType>(s.size()));
  for (size_t i = 0; i < s.size(); ++i) out->SetValue(static_cast<vtkIdType>(i), s[i]);
}
} // namespace

void vtkMTFNCArmPoseEstimator::GetFlags(vtkStringArray* out) { toStrings(this->Internal->estimate.flags, out); }
void vtkMTFNCArmPoseEstimator::GetNotes(vtkStringArray* out) { toStrings(this->Internal->estimate.notes, out); }

bool vtkMTFNCArmPoseEstimator::HasFlag(const char* flag) {
  const auto& f = this->Internal->estimate.flags;
  return flag && std::find(f.begin(), f.end(), flag) != f.end();
}
