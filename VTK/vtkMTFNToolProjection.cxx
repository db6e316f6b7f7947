#include "vtkMTFNToolProjection.h"

#include "vtkMTFNConvert.h"
#include "vtkMTFNErrorGuard.h"

#include "Navigation/ToolProjection.h"

#include <vtkImageData.h>
#include <vtkMatrix4x4.h>
#include <vtkNew.h>
#include <vtkObjectFactory.h>
#include <vtkPointData.h>
#include <vtkUnsignedCharArray.h>

#include <algorithm>

vtkStandardNewMacro(vtkMTFNToolProjection);
vtkCxxSetObjectMacro(vtkMTFNToolProjection, ProjectionMatrix, vtkMatrix4x4);
vtkCxxSetObjectMacro(vtkMTFNToolProjection, TrackerToFG, vtkMatrix4x4);
vtkCxxSetObjectMacro(vtkMTFNToolProjection, ToolToTracker, vtkMatrix4x4);

vtkMTFNToolProjection::vtkMTFNToolProjection() = default;

vtkMTFNToolProjection::~vtkMTFNToolProjection() {
  this->SetProjectionMatrix(nullptr);
  this->SetTrackerToFG(nullptr);
  this->SetToolToTracker(nullptr);
}

void vtkMTFNToolProjection::PrintSelf(ostream& os, vtkIndent indent) {
  this->Superclass::PrintSelf(os, indent);
  os << indent << "Tip: " << this->Tip[0] << ", " << this->Tip[1] << " px\n";
  os << indent << "Shaft: " << this->Shaft[0] << ", " << this->Shaft[1] << " px\n";
  os << indent << "InFront: " << this->InFront << "\n";
}

namespace {
mtfn::ProjectedTool projected(vtkMTFNToolProjection* p) {
  mtfn::ProjectedTool t;
  t.tip = mtfn::Vec2(p->GetTip()[0], p->GetTip()[1]);
  t.shaft = mtfn::Vec2(p->GetShaft()[0], p->GetShaft()[1]);
  t.inFront = p->GetInFront();
  return t;
}
} // namespace

bool vtkMTFNToolProjection::Project() {
  this->ClearLastError();
  return mtfnvtk::guard(MTFN_RECORDER, [&] {
    const mtfn::Mat34 P =
        mtfnvtk::toMat4(this->ProjectionMatrix, "vtkMTFNToolProjection: ProjectionMatrix").topRows<3>();
    const mtfn::ProjectedTool t =
        mtfn::projectTool(P, mtfnvtk::toMat4(this->TrackerToFG, "vtkMTFNToolProjection: TrackerToFG"),
                          mtfnvtk::toMat4(this->ToolToTracker, "vtkMTFNToolProjection: ToolToTracker"),
                          mtfn::Vec3(this->TipInTool), mtfn::Vec3(this->ShaftInTool));
    this->Tip[0] = t.tip.x();
    this->Tip[1] = t.tip.y();
    this->Shaft[0] = t.shaft.x();
    this->Shaft[1] = t.shaft.y();
    this->InFront = t.inFront;
    this->Projected = true;
    this->Modified();
  });
}

bool vtkMTFNToolProjection::DrawRoadmap(vtkImageData* lineIntegral, vtkImageData* out) {
  this->ClearLastError();
  return mtfnvtk::guard(MTFN_RECORDER, [&] {
    if (!this->Projected) throw mtfn::InputError("DrawRoadmap: call Project() first");
    if (!out) throw mtfn::InputError("DrawRoadmap: no output image given");
    const cv::Mat bgr = mtfn::drawRoadmap(mtfnvtk::toImage(lineIntegral, "DrawRoadmap: image"), projected(this));
    out->Initialize();
    out->SetExtent(0, bgr.cols - 1, 0, bgr.rows - 1, 0, 0);
    vtkNew<vtkUnsignedCharArray> rgb;
    rgb->SetName("RGB");
    rgb->SetNumberOfComponents(3);
    rgb->SetNumberOfTuples(static_cast<vtkIdType>(bgr.total()));
    unsigned char* dst = rgb->GetPointer(0);
    for (int r = 0; r < bgr.rows; ++r)
      for (int c = 0; c < bgr.cols; ++c, dst += 3) {
        const cv::Vec3b& px = bgr.at<cv::Vec3b>(r, c);
        dst[0] = px[2]; // OpenCV's BGR to VTK's RGB
        dst[1] = px[1];
        dst[2] = px[0];
      }
    out->GetPointData()->SetScalars(rgb);
  });
}

bool vtkMTFNToolProjection::ComputeRoadmapError(vtkMTFNToolProjection* truth, double su, double sv) {
  this->ClearLastError();
  return mtfnvtk::guard(MTFN_RECORDER, [&] {
    if (!truth) throw mtfn::InputError("ComputeRoadmapError: no truth given");
    if (!(su > 0) || !(sv > 0)) throw mtfn::InputError("ComputeRoadmapError: pixel spacing must be > 0 mm");
    const mtfn::RoadmapError e = mtfn::roadmapError(projected(this), projected(truth), mtfn::Vec2(su, sv));
    this->TipDistanceMm = e.tipDistanceMm;
    this->AngleDeg = e.angleDeg;
  });
}
