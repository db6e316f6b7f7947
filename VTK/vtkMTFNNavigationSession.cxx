#include "vtkMTFNNavigationSession.h"

#include "vtkMTFNCArmCamera.h"
#include "vtkMTFNConvert.h"
#include "vtkMTFNErrorGuard.h"
#include "vtkMTFNFrameDefinition.h"

#include "IO/MonitorLayoutIO.h"
#include "Navigation/NavigationSession.h"

#include <vtkImageData.h>
#include <vtkMatrix4x4.h>
#include <vtkNew.h>
#include <vtkObjectFactory.h>
#include <vtkPointData.h>
#include <vtkStringArray.h>
#include <vtkUnsignedCharArray.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstring>

vtkStandardNewMacro(vtkMTFNNavigationSession);
vtkCxxSetObjectMacro(vtkMTFNNavigationSession, Camera, vtkMTFNCArmCamera);
vtkCxxSetObjectMacro(vtkMTFNNavigationSession, Frame, vtkMTFNFrameDefinition);
vtkCxxSetObjectMacro(vtkMTFNNavigationSession, TrackerToFG, vtkMatrix4x4);
vtkCxxSetObjectMacro(vtkMTFNNavigationSession, InitialPatientToFG, vtkMatrix4x4);
vtkCxxSetObjectMacro(vtkMTFNNavigationSession, CTImage, vtkImageData);
vtkCxxSetObjectMacro(vtkMTFNNavigationSession, IJKToLPSMatrix, vtkMatrix4x4);

vtkMTFNNavigationSession::vtkMTFNNavigationSession() : ToolToPatient(vtkMatrix4x4::New()) {}

vtkMTFNNavigationSession::~vtkMTFNNavigationSession() {
  this->Engine.reset(); // joins the worker before the inputs go
  this->SetCamera(nullptr);
  this->SetFrame(nullptr);
  this->SetTrackerToFG(nullptr);
  this->SetInitialPatientToFG(nullptr);
  this->SetCTImage(nullptr);
  this->SetIJKToLPSMatrix(nullptr);
  this->ToolToPatient->Delete();
}

void vtkMTFNNavigationSession::PrintSelf(ostream& os, vtkIndent indent) {
  this->Superclass::PrintSelf(os, indent);
  os << indent << "Started: " << (this->Engine ? "yes" : "no") << "\n";
  os << indent << "Shot: " << this->ShotIndex << "\n";
  os << indent << "Tip: " << this->Tip[0] << " " << this->Tip[1] << " " << this->Tip[2] << "\n";
  os << indent << "Flags:";
  for (const auto& f : this->Flags) os << " " << f;
  os << "\n";
}

void vtkMTFNNavigationSession::SetTarget(double x, double y, double z) {
  this->Target[0] = x;
  this->Target[1] = y;
  this->Target[2] = z;
  this->HasTarget = true;
  this->Modified();
}

void vtkMTFNNavigationSession::RemoveTarget() {
  this->HasTarget = false;
  this->Modified();
}

namespace {

mtfn::Vec3 vec3(const double v[3]) { return mtfn::Vec3(v[0], v[1], v[2]); }
void copy3(const mtfn::Vec3& v, double out[3]) {
  for (int k = 0; k < 3; ++k) out[k] = v[k];
}

void toStrings(const std::vector<std::string>& in, vtkStringArray* out) {
  if (!out) return;
  out->Reset();
  for (const auto& s : in) out->InsertNextValue(s);
}

/// A rigid matrix or InputError naming `what` (OpenIGTLink's float32 matrices are rigid to
/// about 1e-7; 1e-4 accepts them and refuses a scaled or sheared matrix).
mtfn::Mat4 rigid(vtkMatrix4x4* m, const char* what) {
  const mtfn::Mat4 T = mtfnvtk::toMat4(m, what);
  if (const std::string why = mtfn::rigidTransformProblem(T, 1e-4); !why.empty())
    throw mtfn::InputError(std::string(what) + " is not rigid: " + why);
  return T;
}

/// A grabbed frame as the session takes it: 8-bit grey, BGR or BGRA as received, other
/// scalar types as one float channel. Row v = the image's j index.
cv::Mat monitorImage(vtkImageData* image) {
  if (!image) throw mtfn::InputError("AddMonitorFrame: no image given");
  const int* dims = image->GetDimensions();
  const int n = image->GetNumberOfScalarComponents();
  if (image->GetScalarType() != VTK_UNSIGNED_CHAR || !(n == 1 || n == 3 || n == 4))
    return mtfnvtk::toImage(image, "AddMonitorFrame: image");
  if (dims[2] != 1 || dims[0] < 1 || dims[1] < 1 || !image->GetScalarPointer())
    throw mtfn::InputError("AddMonitorFrame: the image must be one non-empty slice");
  cv::Mat m = cv::Mat(dims[1], dims[0], CV_8UC(n), image->GetScalarPointer()).clone();
  if (n == 3) cv::cvtColor(m, m, cv::COLOR_RGB2BGR);
  if (n == 4) cv::cvtColor(m, m, cv::COLOR_RGBA2BGRA);
  return m;
}

mtfn::TrackerSample trackerSample(vtkMatrix4x4* m, const char* status, double senderTime, const char* what) {
  mtfn::TrackerSample s;
  s.toolToTracker = rigid(m, what);
  s.status = status ? status : "";
  s.senderTime = senderTime;
  s.received = mtfn::NavClock::now();
  return s;
}

void copyMatrix(const double* rowMajor16, vtkMatrix4x4* out) { out->DeepCopy(rowMajor16); }

} // namespace

bool vtkMTFNNavigationSession::Start() {
  this->ClearLastError();
  this->Stop();
  return mtfnvtk::guard(MTFN_RECORDER, [&] {
    const mtfn::CArmCamera camera = mtfnvtk::toCamera(this->Camera, "vtkMTFNNavigationSession: Camera");
    if (!this->Frame) throw mtfn::InputError("vtkMTFNNavigationSession: no Frame given");
    if (!this->TrackerToFG) throw mtfn::InputError("vtkMTFNNavigationSession: no TrackerToFG given");
    mtfn::NavigationConfig c;
    c.carm.width = camera.width();
    c.carm.height = camera.height();
    c.carm.pixelSpacing = camera.pixelSpacing();
    c.carm.sid = camera.sid();
    if (this->Camera->GetPrincipalPointSet()) c.carm.principalPoint = camera.principalPoint();
    c.frame = this->Frame->GetDefinition();
    c.trackerToFG = mtfnvtk::toMat4(this->TrackerToFG, "vtkMTFNNavigationSession: TrackerToFG");
    if (this->InitialPatientToFG)
      c.initialPatientToFG = rigid(this->InitialPatientToFG, "vtkMTFNNavigationSession: InitialPatientToFG");
    c.tipInTool = vec3(this->TipInTool);
    c.shaftInTool = vec3(this->ShaftInTool);
    if (this->HasTarget) c.target = vec3(this->Target);
    c.monitorI0 = this->MonitorI0;
    c.monitorGamma = this->MonitorGamma;
    if (!this->MonitorLayoutFile.empty()) c.layout = mtfn::readMonitorLayout(this->MonitorLayoutFile);
    if (!(this->StaleSeconds > 0)) throw mtfn::InputError("vtkMTFNNavigationSession: StaleSeconds must be > 0");
    c.staleSeconds = this->StaleSeconds;
    c.trackerTimeOffset = this->TrackerTimeOffset;
    std::shared_ptr<const mtfn::VolumeF> ct;
    if (this->CTImage)
      ct = std::make_shared<const mtfn::VolumeF>(
          mtfnvtk::toVolume(this->CTImage, this->IJKToLPSMatrix, "vtkMTFNNavigationSession: CTImage"));
    this->Engine = std::make_shared<mtfn::NavigationSession>(std::move(c), std::move(ct));
    this->Update();
  });
}

void vtkMTFNNavigationSession::Stop() {
  this->Engine.reset();
  this->LastFrameWasNewShot = false;
  this->HaveCalibration = this->HaveTool = false;
  this->ShotIndex = -1;
  this->ToolSenderTime = this->FrameSenderTime = 0;
  this->ToolToPatient->Identity();
  this->Planes.clear();
  this->Flags.clear();
  this->Reports.clear();
  this->HasTargetDistance = false;
  this->OverlayInFront = false;
  this->Modified();
}

bool vtkMTFNNavigationSession::AddMonitorFrame(vtkImageData* image, double senderTime) {
  this->ClearLastError();
  this->LastFrameWasNewShot = false;
  return mtfnvtk::guard(MTFN_RECORDER, [&] {
    if (!this->Engine) throw mtfn::InputError("AddMonitorFrame: call Start() first");
    mtfn::MonitorFrame f;
    f.image = monitorImage(image);
    f.senderTime = senderTime;
    f.received = mtfn::NavClock::now();
    this->LastFrameWasNewShot = this->Engine->onFrame(f);
  });
}

bool vtkMTFNNavigationSession::AddToolSample(vtkMatrix4x4* toolToTracker, const char* status, double senderTime) {
  this->ClearLastError();
  return mtfnvtk::guard(MTFN_RECORDER, [&] {
    if (!this->Engine) throw mtfn::InputError("AddToolSample: call Start() first");
    this->Engine->onToolSample(trackerSample(toolToTracker, status, senderTime, "AddToolSample: ToolToTracker"));
    this->Update();
  });
}

bool vtkMTFNNavigationSession::AddReferenceSample(vtkMatrix4x4* referenceToTracker, const char* status,
                                                  double senderTime) {
  this->ClearLastError();
  return mtfnvtk::guard(MTFN_RECORDER, [&] {
    if (!this->Engine) throw mtfn::InputError("AddReferenceSample: call Start() first");
    this->Engine->onReferenceSample(
        trackerSample(referenceToTracker, status, senderTime, "AddReferenceSample: ReferenceToTracker"));
  });
}

bool vtkMTFNNavigationSession::Update() {
  if (!this->Engine) {
    this->SetLastError(mtfnvtk::InputErrorKind, "Update: call Start() first");
    return false;
  }
  const mtfn::NavigationState st = this->Engine->state();
  this->HaveCalibration = st.haveCalibration;
  this->HaveTool = st.haveTool;
  this->ShotIndex = st.shot;
  this->ToolSenderTime = st.toolSenderTime;
  this->FrameSenderTime = st.frameSenderTime;
  this->Flags = st.flags;
  this->Planes.clear();
  if (st.haveCalibration) {
    mtfnvtk::fromMat4(st.eq2.toolToPatient, this->ToolToPatient);
    copy3(st.eq2.tip, this->Tip);
    copy3(st.eq2.direction, this->Direction);
    this->HasTargetDistance = st.eq2.targetDistanceMm.has_value();
    this->TargetDistance = st.eq2.targetDistanceMm.value_or(0);
    for (int k = 0; k < 2; ++k) {
      this->OverlayTip[k] = st.eq1.tip[k];
      this->OverlayShaft[k] = st.eq1.shaft[k];
    }
    this->OverlayInFront = st.eq1.inFront;
    for (const auto& p : st.planes) {
      Plane q;
      q.name = p.name;
      copy3(p.origin, q.origin);
      copy3(p.uAxis, q.u);
      copy3(p.vAxis, q.v);
      this->Planes.push_back(q);
    }
  } else {
    this->HasTargetDistance = false;
    this->OverlayInFront = false;
  }
  this->Reports.clear();
  for (const mtfn::ShotReport& r : this->Engine->shotReports()) {
    Report q;
    q.index = r.index;
    q.fiducials = r.fiducials;
    q.poseOk = r.poseOk;
    q.registered = r.registered;
    q.cancelled = r.cancelled;
    q.cost = r.cost;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 4; ++j) q.P[4 * i + j] = r.P(i, j);
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) {
        q.FGToSource[4 * i + j] = r.FGToSource(i, j);
        q.patientToSource[4 * i + j] = r.patientToSource(i, j);
      }
    q.flags = r.flags;
    q.notes = r.notes;
    this->Reports.push_back(std::move(q));
  }
  this->Modified();
  return true;
}

const char* vtkMTFNNavigationSession::GetReslicePlaneName(int i) {
  return i >= 0 && i < static_cast<int>(this->Planes.size()) ? this->Planes[size_t(i)].name.c_str() : "";
}

#define MTFN_PLANE_VECTOR(Name, member)                                                 \
  bool vtkMTFNNavigationSession::GetReslicePlane##Name(int i, double out[3]) {          \
    if (i < 0 || i >= static_cast<int>(this->Planes.size())) return false;              \
    std::copy(this->Planes[size_t(i)].member, this->Planes[size_t(i)].member + 3, out); \
    return true;                                                                        \
  }
MTFN_PLANE_VECTOR(Origin, origin)
MTFN_PLANE_VECTOR(UAxis, u)
MTFN_PLANE_VECTOR(VAxis, v)
#undef MTFN_PLANE_VECTOR

bool vtkMTFNNavigationSession::GetReslicePlaneNormal(int i, double normal[3]) {
  if (i < 0 || i >= static_cast<int>(this->Planes.size())) return false;
  copy3(vec3(this->Planes[size_t(i)].u).cross(vec3(this->Planes[size_t(i)].v)), normal);
  return true;
}

bool vtkMTFNNavigationSession::GetReslicePlaneToPatient(int i, vtkMatrix4x4* out) {
  if (!out || i < 0 || i >= static_cast<int>(this->Planes.size())) return false;
  const Plane& p = this->Planes[size_t(i)];
  double n[3];
  this->GetReslicePlaneNormal(i, n);
  out->Identity();
  for (int r = 0; r < 3; ++r) {
    out->SetElement(r, 0, p.u[r]);
    out->SetElement(r, 1, p.v[r]);
    out->SetElement(r, 2, n[r]);
    out->SetElement(r, 3, p.origin[r]);
  }
  return true;
}

void vtkMTFNNavigationSession::GetFlags(vtkStringArray* out) { toStrings(this->Flags, out); }

const char* vtkMTFNNavigationSession::GetFlag(int i) {
  return i >= 0 && i < static_cast<int>(this->Flags.size()) ? this->Flags[size_t(i)].c_str() : "";
}

bool vtkMTFNNavigationSession::HasFlag(const char* flag) {
  return flag && std::find(this->Flags.begin(), this->Flags.end(), flag) != this->Flags.end();
}

bool vtkMTFNNavigationSession::GetShotImage(vtkImageData* out) {
  this->ClearLastError();
  return mtfnvtk::guard(MTFN_RECORDER, [&] {
    if (!this->Engine) throw mtfn::InputError("GetShotImage: call Start() first");
    if (!out) throw mtfn::InputError("GetShotImage: no output image given");
    const cv::Mat L = this->Engine->shotImage();
    if (L.empty()) throw mtfn::InputError("GetShotImage: no shot has been processed yet");
    const double* sp = this->Camera ? this->Camera->GetPixelSpacing() : nullptr;
    mtfnvtk::fromImage(L, sp ? sp[0] : 1.0, sp ? sp[1] : 1.0, out);
  });
}

bool vtkMTFNNavigationSession::DrawRoadmap(vtkImageData* out) {
  this->ClearLastError();
  return mtfnvtk::guard(MTFN_RECORDER, [&] {
    if (!this->Engine) throw mtfn::InputError("DrawRoadmap: call Start() first");
    if (!out) throw mtfn::InputError("DrawRoadmap: no output image given");
    const cv::Mat L = this->Engine->shotImage();
    if (L.empty() || !this->HaveCalibration || !this->HaveTool)
      throw mtfn::InputError("DrawRoadmap: no shot and tool sample to draw yet");
    mtfn::ProjectedTool tool;
    tool.tip = mtfn::Vec2(this->OverlayTip[0], this->OverlayTip[1]);
    tool.shaft = mtfn::Vec2(this->OverlayShaft[0], this->OverlayShaft[1]);
    tool.inFront = this->OverlayInFront;
    const cv::Mat bgr = mtfn::drawRoadmap(L, tool);
    out->Initialize();
    out->SetExtent(0, bgr.cols - 1, 0, bgr.rows - 1, 0, 0);
    vtkNew<vtkUnsignedCharArray> rgb;
    rgb->SetName("RGB");
    rgb->SetNumberOfComponents(3);
    rgb->SetNumberOfTuples(static_cast<vtkIdType>(bgr.total()));
    cv::Mat dst(bgr.rows, bgr.cols, CV_8UC3, rgb->GetPointer(0));
    cv::cvtColor(bgr, dst, cv::COLOR_BGR2RGB); // VTK's RGB, row v = j
    out->GetPointData()->SetScalars(rgb);
  });
}

bool vtkMTFNNavigationSession::GetBusy() { return this->Engine && this->Engine->busy(); }

bool vtkMTFNNavigationSession::WaitIdle(double timeoutSeconds) {
  if (!this->Engine) return true;
  const bool idle = this->Engine->waitIdle(timeoutSeconds);
  this->Update();
  return idle;
}

const vtkMTFNNavigationSession::Report* vtkMTFNNavigationSession::ReportAt(int i) {
  return i >= 0 && i < static_cast<int>(this->Reports.size()) ? &this->Reports[size_t(i)] : nullptr;
}

int vtkMTFNNavigationSession::GetShotReportIndex(int i) {
  const Report* r = this->ReportAt(i);
  return r ? r->index : -1;
}
bool vtkMTFNNavigationSession::GetShotReportPoseOk(int i) {
  const Report* r = this->ReportAt(i);
  return r && r->poseOk;
}
int vtkMTFNNavigationSession::GetShotReportFiducials(int i) {
  const Report* r = this->ReportAt(i);
  return r ? r->fiducials : 0;
}
bool vtkMTFNNavigationSession::GetShotReportRegistered(int i) {
  const Report* r = this->ReportAt(i);
  return r && r->registered;
}
bool vtkMTFNNavigationSession::GetShotReportCancelled(int i) {
  const Report* r = this->ReportAt(i);
  return r && r->cancelled;
}
double vtkMTFNNavigationSession::GetShotReportCost(int i) {
  const Report* r = this->ReportAt(i);
  return r ? r->cost : 0;
}

bool vtkMTFNNavigationSession::GetShotReportProjectionMatrix(int i, vtkMatrix4x4* out) {
  const Report* r = this->ReportAt(i);
  if (!r || !out) return false;
  double m[16] = {0};
  std::memcpy(m, r->P, sizeof r->P);
  m[15] = 1; // row 3 only keeps the 4 x 4 well formed; it is not part of P
  copyMatrix(m, out);
  return true;
}
bool vtkMTFNNavigationSession::GetShotReportFGToSource(int i, vtkMatrix4x4* out) {
  const Report* r = this->ReportAt(i);
  if (!r || !out) return false;
  copyMatrix(r->FGToSource, out);
  return true;
}
bool vtkMTFNNavigationSession::GetShotReportPatientToSource(int i, vtkMatrix4x4* out) {
  const Report* r = this->ReportAt(i);
  if (!r || !out) return false;
  copyMatrix(r->patientToSource, out);
  return true;
}
bool vtkMTFNNavigationSession::GetShotReportFlags(int i, vtkStringArray* out) {
  const Report* r = this->ReportAt(i);
  if (!r || !out) return false;
  toStrings(r->flags, out);
  return true;
}
bool vtkMTFNNavigationSession::GetShotReportNotes(int i, vtkStringArray* out) {
  const Report* r = this->ReportAt(i);
  if (!r || !out) return false;
  toStrings(r->notes, out);
  return true;
}
