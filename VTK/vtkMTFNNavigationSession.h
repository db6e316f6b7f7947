#pragma once
// The live navigation session (Docs/Navigation.md) for Python and Slicer: monitor frames and
// tracker samples in, the navigation out, never blocking the caller. Each new X-ray shot is
// handed to a background worker (C-arm pose from the frame's fiducials, then, with a CT, the
// fluoro-CT registration); every tool sample is navigated at once on the last shot's
// calibration:
//   - 2D (Eq. 1): the tool's tip and a shaft point projected onto the shot, px of the fluoro
//     image (u column, v row);
//   - 3D (Eq. 2): T_Tool^Patient and the tip in the CT (Patient = CT LPS, mm), its distance to
//     the target;
//   - four reslice planes through the tip (axial, sagittal, coronal, along the needle);
//   - the flags that say how far to trust them (names as MTFluoroNavLib/flags.py words them).
//
// Use: set the configuration, Start(), then feed AddMonitorFrame / AddToolSample /
// AddReferenceSample (in Slicer from the OpenIGTLinkIF nodes; in plain Python a
// vtkMTFNOpenIGTLinkFeed polls a PlusServer), and read the state after each AddToolSample or
// Update(). Without a CT, Eq. 2 uses InitialPatientToFG as the patient pose (no registration).
// The configuration is read by Start(); changing it later takes effect at the next Start().
#include "vtkMTFNModule.h"
#include "vtkMTFNObject.h"

#include <memory>
#include <string>
#include <vector>

class vtkImageData;
class vtkMatrix4x4;
class vtkStringArray;
class vtkMTFNCArmCamera;
class vtkMTFNFrameDefinition;
#ifndef __VTK_WRAP__
namespace mtfn {
class NavigationSession;
}
#endif

class VTKMTFN_EXPORT vtkMTFNNavigationSession : public vtkMTFNObject {
public:
  static vtkMTFNNavigationSession* New();
  vtkTypeMacro(vtkMTFNNavigationSession, vtkMTFNObject);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  // ---- configuration (read by Start())
  /// The fluoro image's geometry (image size after the layout's crop, pixel spacing, SID).
  virtual void SetCamera(vtkMTFNCArmCamera* camera);
  vtkGetObjectMacro(Camera, vtkMTFNCArmCamera);
  virtual void SetFrame(vtkMTFNFrameDefinition* frame);
  vtkGetObjectMacro(Frame, vtkMTFNFrameDefinition);
  /// T_MT^FG, the tracker calibration (rigid, mm).
  virtual void SetTrackerToFG(vtkMatrix4x4* matrix);
  vtkGetObjectMacro(TrackerToFG, vtkMatrix4x4);
  /// T_Patient^FG the first registration starts from (init.json); without a CT the patient
  /// pose Eq. 2 uses. Default identity.
  virtual void SetInitialPatientToFG(vtkMatrix4x4* matrix);
  vtkGetObjectMacro(InitialPatientToFG, vtkMatrix4x4);
  /// The CT in HU (geometry as for vtkMTFNDRRFilter: its own oriented geometry, or
  /// IJKToLPSMatrix). None: no registration.
  virtual void SetCTImage(vtkImageData* ct);
  vtkGetObjectMacro(CTImage, vtkImageData);
  virtual void SetIJKToLPSMatrix(vtkMatrix4x4* matrix);
  vtkGetObjectMacro(IJKToLPSMatrix, vtkMatrix4x4);
  /// The tool's tip (pivot calibration) and a point up its shaft, tool frame, mm (defaults:
  /// the tip at the sensor origin, the shaft 50 mm along +z, as Plus needles point along -z).
  vtkSetVector3Macro(TipInTool, double);
  vtkGetVector3Macro(TipInTool, double);
  vtkSetVector3Macro(ShaftInTool, double);
  vtkGetVector3Macro(ShaftInTool, double);
  /// The planned target, Patient mm; RemoveTarget() for none (the default).
  void SetTarget(double x, double y, double z);
  void RemoveTarget();
  vtkGetVector3Macro(Target, double);
  vtkGetMacro(HasTarget, bool);
  /// Monitor grey v -> line integral: L = -ln(v / MonitorI0) / MonitorGamma (defaults 255, 1).
  vtkSetMacro(MonitorI0, double);
  vtkGetMacro(MonitorI0, double);
  vtkSetMacro(MonitorGamma, double);
  vtkGetMacro(MonitorGamma, double);
  /// A monitor layout file (Resources/MonitorLayouts): crop the fluoro region and read the
  /// SID by OCR on each shot. "" (default): the frame is the fluoro image.
  void SetMonitorLayoutFile(const char* path) { this->MonitorLayoutFile = path ? path : ""; }
  const char* GetMonitorLayoutFile() { return this->MonitorLayoutFile.c_str(); }
  /// No tool sample for longer than this (s): "stale_tool". Default 0.5.
  vtkSetMacro(StaleSeconds, double);
  vtkGetMacro(StaleSeconds, double);
  /// s added to tracker timestamps to compare them with the image's. Default 0.
  vtkSetMacro(TrackerTimeOffset, double);
  vtkGetMacro(TrackerTimeOffset, double);

  /// Start a session from the configuration (a running one is stopped first): false, with the
  /// error, for a missing camera or frame, a non-rigid TrackerToFG, a bad CT.
  bool Start();
  /// Stop the worker (a running registration is cancelled) and drop the state.
  void Stop();
  bool GetStarted() { return this->Engine != nullptr; }

  // ---- input (each false, with the error, before Start() or for bad input)
  /// A grabbed monitor frame: 8-bit grey or RGB (3 components; other scalar types as grey),
  /// row v = the image's j index, and the sender's timestamp (s). Returns true, with
  /// GetLastFrameWasNewShot() true, when it is a new shot (then handed to the worker).
  bool AddMonitorFrame(vtkImageData* image, double senderTime);
  vtkGetMacro(LastFrameWasNewShot, bool);
  /// A sample of the navigated tool: T_Tool^MT (ToolToTracker, mm), Plus's status ("OK", ...,
  /// "" when the sender does not say) and the sender's timestamp (s). Navigates it: the state
  /// below is this sample's.
  bool AddToolSample(vtkMatrix4x4* toolToTracker, const char* status, double senderTime);
  /// A sample of the reference sensor on the frame (ReferenceToTracker): detects a frame that
  /// moved between shots.
  bool AddReferenceSample(vtkMatrix4x4* referenceToTracker, const char* status, double senderTime);
  /// Refresh the state from the session as of now: the flags' staleness, a shot the worker
  /// finished since the last tool sample.
  bool Update();

  // ---- state (of the last AddToolSample or Update())
  vtkGetMacro(HaveCalibration, bool); ///< a shot's calibration is in use
  vtkGetMacro(HaveTool, bool);        ///< a tool sample has been navigated
  vtkGetMacro(ShotIndex, int);        ///< the shot in use, from 0; -1 before the first
  vtkGetMacro(ToolSenderTime, double);
  vtkGetMacro(FrameSenderTime, double);
  /// T_Tool^Patient (Eq. 2), rigid, mm.
  vtkGetObjectMacro(ToolToPatient, vtkMatrix4x4);
  vtkGetVector3Macro(Tip, double);       ///< Patient mm
  vtkGetVector3Macro(Direction, double); ///< unit, shaft -> tip, Patient
  vtkGetMacro(HasTargetDistance, bool);
  vtkGetMacro(TargetDistance, double); ///< |tip - target|, mm
  /// Eq. 1 on the shot in use: px of the fluoro image; InFront when both points lie in front
  /// of the source.
  vtkGetVector2Macro(OverlayTip, double);
  vtkGetVector2Macro(OverlayShaft, double);
  vtkGetMacro(OverlayInFront, bool);
  /// The reslice planes through the tip: 0 axial, 1 sagittal, 2 coronal, 3 along the needle.
  /// Pixel (c, r) of a W x H slice of spacing s lies at origin + (c - (W-1)/2) s u +
  /// (r - (H-1)/2) s v (Patient mm); normal = u x v. -1 / "" / false for a bad index.
  int GetNumberOfReslicePlanes() { return static_cast<int>(this->Planes.size()); }
  const char* GetReslicePlaneName(int i);
  bool GetReslicePlaneOrigin(int i, double origin[3]);
  bool GetReslicePlaneUAxis(int i, double axis[3]);
  bool GetReslicePlaneVAxis(int i, double axis[3]);
  bool GetReslicePlaneNormal(int i, double normal[3]);
  /// Plane to Patient: columns u, v, normal, origin (the form of a slice node's SliceToRAS,
  /// in LPS).
  bool GetReslicePlaneToPatient(int i, vtkMatrix4x4* out);
  /// The flags, sorted ("no_shot", "stale_tool", "registration_pending", ...).
  void GetFlags(vtkStringArray* out);
  int GetNumberOfFlags() { return static_cast<int>(this->Flags.size()); }
  const char* GetFlag(int i);
  bool HasFlag(const char* flag);
  /// The fluoro image of the shot in use (line integral, W x H x 1 float), false before one.
  bool GetShotImage(vtkImageData* out);
  /// The roadmap: the shot windowed to grey with the tool drawn (RGB, unsigned char).
  bool DrawRoadmap(vtkImageData* out);
  /// Whether the worker is processing a shot (pose or registration).
  bool GetBusy();
  /// Wait until the worker has nothing queued or running (scripts and tests; a GUI should
  /// poll GetBusy() instead). False on timeout.
  bool WaitIdle(double timeoutSeconds);

  // ---- what the worker made of each shot, in the order finished (refreshed by Update())
  int GetNumberOfShotReports() { return static_cast<int>(this->Reports.size()); }
  int GetShotReportIndex(int i);
  bool GetShotReportPoseOk(int i);
  int GetShotReportFiducials(int i);
  bool GetShotReportRegistered(int i);
  bool GetShotReportCancelled(int i);
  double GetShotReportCost(int i);
  /// The shot's P (rows 0-2, FG -> px), T_FG^Source and T_Patient^Source.
  bool GetShotReportProjectionMatrix(int i, vtkMatrix4x4* out);
  bool GetShotReportFGToSource(int i, vtkMatrix4x4* out);
  bool GetShotReportPatientToSource(int i, vtkMatrix4x4* out);
  bool GetShotReportFlags(int i, vtkStringArray* out);
  bool GetShotReportNotes(int i, vtkStringArray* out);

#ifndef __VTK_WRAP__
  /// The engine's session (for vtkMTFNOpenIGTLinkFeed, which feeds it and then calls
  /// Update()); null before Start().
  std::shared_ptr<mtfn::NavigationSession> GetEngineSession() const { return this->Engine; }
#endif

protected:
  vtkMTFNNavigationSession();
  ~vtkMTFNNavigationSession() override;

  vtkMTFNCArmCamera* Camera = nullptr;
  vtkMTFNFrameDefinition* Frame = nullptr;
  vtkMatrix4x4* TrackerToFG = nullptr;
  vtkMatrix4x4* InitialPatientToFG = nullptr;
  vtkImageData* CTImage = nullptr;
  vtkMatrix4x4* IJKToLPSMatrix = nullptr;
  double TipInTool[3] = {0, 0, 0};
  double ShaftInTool[3] = {0, 0, 50};
  double Target[3] = {0, 0, 0};
  bool HasTarget = false;
  double MonitorI0 = 255, MonitorGamma = 1;
  std::string MonitorLayoutFile;
  double StaleSeconds = 0.5, TrackerTimeOffset = 0;

  bool LastFrameWasNewShot = false;
  bool HaveCalibration = false, HaveTool = false;
  int ShotIndex = -1;
  double ToolSenderTime = 0, FrameSenderTime = 0;
  vtkMatrix4x4* ToolToPatient = nullptr;
  double Tip[3] = {0, 0, 0};
  double Direction[3] = {0, 0, 1};
  bool HasTargetDistance = false;
  double TargetDistance = 0;
  double OverlayTip[2] = {0, 0}, OverlayShaft[2] = {0, 0};
  bool OverlayInFront = false;
  struct Plane {
    std::string name;
    double origin[3], u[3], v[3];
  };
  std::vector<Plane> Planes;
  std::vector<std::string> Flags;
  struct Report {
    int index = 0, fiducials = 0;
    bool poseOk = false, registered = false, cancelled = false;
    double cost = 0;
    double P[12] = {0}, FGToSource[16] = {0}, patientToSource[16] = {0};
    std::vector<std::string> flags, notes;
  };
  std::vector<Report> Reports;

private:
  vtkMTFNNavigationSession(const vtkMTFNNavigationSession&) = delete;
  void operator=(const vtkMTFNNavigationSession&) = delete;
  std::shared_ptr<mtfn::NavigationSession> Engine;
  const Report* ReportAt(int i);
};
