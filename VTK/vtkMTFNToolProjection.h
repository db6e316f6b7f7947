#pragma once
// 2D navigation (the virtual roadmap): a tracked tool projected onto the last fluoro shot,
// u ~ P T_MT^FG T_Tool^MT x_tool, its tip and a point up its shaft in full-resolution pixels;
// the roadmap picture a clinician sees; and the roadmap error between two projections
// (tip distance in detector-plane mm and the angle between the projected needles).
#include "vtkMTFNModule.h"
#include "vtkMTFNObject.h"

class vtkImageData;
class vtkMatrix4x4;

class VTKMTFN_EXPORT vtkMTFNToolProjection : public vtkMTFNObject {
public:
  static vtkMTFNToolProjection* New();
  vtkTypeMacro(vtkMTFNToolProjection, vtkMTFNObject);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  /// P (rows 0-2; FG -> px) of the shot, e.g. vtkMTFNCArmPoseEstimator's.
  virtual void SetProjectionMatrix(vtkMatrix4x4* P);
  vtkGetObjectMacro(ProjectionMatrix, vtkMatrix4x4);
  /// T_MT^FG (tracker calibration) and T_Tool^MT (the tool's tracked pose).
  virtual void SetTrackerToFG(vtkMatrix4x4* T);
  vtkGetObjectMacro(TrackerToFG, vtkMatrix4x4);
  virtual void SetToolToTracker(vtkMatrix4x4* T);
  vtkGetObjectMacro(ToolToTracker, vtkMatrix4x4);
  /// The tip (pivot calibration) and a point up the shaft, in the tool frame (mm).
  vtkSetVector3Macro(TipInTool, double);
  vtkGetVector3Macro(TipInTool, double);
  vtkSetVector3Macro(ShaftInTool, double);
  vtkGetVector3Macro(ShaftInTool, double);

  bool Project();
  vtkGetVector2Macro(Tip, double);   ///< px
  vtkGetVector2Macro(Shaft, double); ///< px
  vtkGetMacro(InFront, bool);        ///< both points in front of the source

  /// The roadmap: `lineIntegral` windowed to grey with the needle drawn, as an RGB image
  /// (unsigned char, 3 components) of the same size. Uses the last Project().
  bool DrawRoadmap(vtkImageData* lineIntegral, vtkImageData* out);

  /// The roadmap error of this projection against `truth` (another projected tool), pixel
  /// spacing in mm: tip distance (mm, detector plane) and angle between the needles (deg).
  bool ComputeRoadmapError(vtkMTFNToolProjection* truth, double su, double sv);
  vtkGetMacro(TipDistanceMm, double);
  vtkGetMacro(AngleDeg, double);

protected:
  vtkMTFNToolProjection();
  ~vtkMTFNToolProjection() override;

  vtkMatrix4x4* ProjectionMatrix = nullptr;
  vtkMatrix4x4* TrackerToFG = nullptr;
  vtkMatrix4x4* ToolToTracker = nullptr;
  double TipInTool[3] = {0, 0, 0};
  double ShaftInTool[3] = {0, 0, -50};
  double Tip[2] = {0, 0};
  double Shaft[2] = {0, 0};
  bool InFront = false;
  bool Projected = false;
  double TipDistanceMm = 0, AngleDeg = 0;

private:
  vtkMTFNToolProjection(const vtkMTFNToolProjection&) = delete;
  void operator=(const vtkMTFNToolProjection&) = delete;
};
