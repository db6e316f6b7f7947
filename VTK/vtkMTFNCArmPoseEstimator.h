#pragma once
// The C-arm pose from one fluoro image of the mounting frame: the engine's fiducial
// detection, matching to the frame definition, DLT (P, for 2D navigation) and PnP with the
// nominal intrinsics (T_FG^Source, for 3D navigation), with its flags
// (low_fiducial_count, dlt_unavailable, sid_mismatch) and notes in plain words.
#include "vtkMTFNModule.h"
#include "vtkMTFNObject.h"

#include <memory>

class vtkImageData;
class vtkIntArray;
class vtkMatrix4x4;
class vtkPoints;
class vtkStringArray;
class vtkMTFNCArmCamera;
class vtkMTFNFrameDefinition;

class VTKMTFN_EXPORT vtkMTFNCArmPoseEstimator : public vtkMTFNObject {
public:
  static vtkMTFNCArmPoseEstimator* New();
  vtkTypeMacro(vtkMTFNCArmPoseEstimator, vtkMTFNObject);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  /// The fluoro image in the line-integral domain (W x H x 1, the camera's size; see
  /// vtkMTFNCaseReader for converting a display image).
  virtual void SetInputImage(vtkImageData* image);
  vtkGetObjectMacro(InputImage, vtkImageData);
  virtual void SetCamera(vtkMTFNCArmCamera* camera);
  vtkGetObjectMacro(Camera, vtkMTFNCArmCamera);
  virtual void SetFrame(vtkMTFNFrameDefinition* frame);
  vtkGetObjectMacro(Frame, vtkMTFNFrameDefinition);
  /// Optional rough prior T_FG^Source (the previous shot); null: prior-free matching.
  virtual void SetPriorFGToSource(vtkMatrix4x4* prior);
  vtkGetObjectMacro(PriorFGToSource, vtkMatrix4x4);
  /// Threads for detection and matching; 0 (default): all cores.
  vtkSetMacro(NumberOfThreads, int);
  vtkGetMacro(NumberOfThreads, int);

  /// Run the estimation. False (ProcessingError) when no pose can be given: fewer than 4
  /// fiducials matched, or an image stored mirrored (the message says so).
  bool Estimate();

  /// Results of the last successful Estimate().
  vtkGetObjectMacro(FGToSource, vtkMatrix4x4);       ///< T_FG^Source by PnP (mm)
  vtkGetObjectMacro(ProjectionMatrix, vtkMatrix4x4); ///< P in rows 0-2: the DLT's, else K [R|t] of PnP
  vtkGetMacro(HasDLT, bool);
  /// Reprojection RMS (px) of P, as result.json's reprojection_rms_px: the DLT's when it
  /// ran, else PnP's; PnPRMSPx is PnP's (nominal intrinsics) in either case.
  vtkGetMacro(ReprojectionRMSPx, double);
  vtkGetMacro(PnPRMSPx, double);
  vtkGetMacro(DLTSID, double); ///< SID implied by the DLT (mm); 0 without DLT
  int GetNumberOfMatchedFiducials();
  /// Ids of the matched fiducials and their detected centres (u, v, 0) in px.
  void GetMatchedFiducialIds(vtkIntArray* out);
  void GetMatchedPoints(vtkPoints* out);
  int GetNumberOfDetections();
  void GetFlags(vtkStringArray* out);
  void GetNotes(vtkStringArray* out);
  bool HasFlag(const char* flag);

protected:
  vtkMTFNCArmPoseEstimator();
  ~vtkMTFNCArmPoseEstimator() override;

  vtkImageData* InputImage = nullptr;
  vtkMTFNCArmCamera* Camera = nullptr;
  vtkMTFNFrameDefinition* Frame = nullptr;
  vtkMatrix4x4* PriorFGToSource = nullptr;
  int NumberOfThreads = 0;
  vtkMatrix4x4* FGToSource = nullptr;
  vtkMatrix4x4* ProjectionMatrix = nullptr;
  bool HasDLT = false;
  double ReprojectionRMSPx = 0;
  double PnPRMSPx = 0;
  double DLTSID = 0;

private:
  vtkMTFNCArmPoseEstimator(const vtkMTFNCArmPoseEstimator&) = delete;
  void operator=(const vtkMTFNCArmPoseEstimator&) = delete;
  struct Internals;
  std::unique_ptr<Internals> Internal;
};
