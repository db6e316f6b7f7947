#pragma once
// Pivot calibration of a tracked tool: poses T_Tool^MT recorded while the tool pivots about
// its tip in a divot give the tip in the tool frame r, the pivot point in MT p, and the tip
// frame T_ToolTip^Tool (as SlicerIGT's Pivot Calibration defines it). Poses are added one by
// one (e.g. from an observer of the tool's transform) or as a list; too little rotation, too
// many outliers or an RMS error above the limit are refused with the reason.
#include "vtkMTFNModule.h"
#include "vtkMTFNObject.h"

#include <memory>

class vtkDoubleArray;
class vtkIntArray;
class vtkMatrix4x4;

class VTKMTFN_EXPORT vtkMTFNPivotCalibration : public vtkMTFNObject {
public:
  static vtkMTFNPivotCalibration* New();
  vtkTypeMacro(vtkMTFNPivotCalibration, vtkMTFNObject);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  /// Add one pose T_Tool^MT (copied). False for a null or non-finite matrix.
  bool AddToolToTracker(vtkMatrix4x4* toolToTracker);
  void RemoveAllPoses();
  int GetNumberOfPoses();

  /// At least this many poses (default 10, as SlicerIGT).
  vtkSetMacro(MinimumNumberOfPoses, int);
  vtkGetMacro(MinimumNumberOfPoses, int);
  /// The largest rotation between two poses must reach this (deg; default 15).
  vtkSetMacro(MinimumRotationSpreadDeg, double);
  vtkGetMacro(MinimumRotationSpreadDeg, double);
  /// Refuse an RMS error above this (mm; default 2).
  vtkSetMacro(MaximumRMSErrorMm, double);
  vtkGetMacro(MaximumRMSErrorMm, double);
  /// Reject outlier poses and refit (default on).
  vtkSetMacro(RemoveOutliers, bool);
  vtkGetMacro(RemoveOutliers, bool);
  vtkBooleanMacro(RemoveOutliers, bool);

  bool Calibrate();

  vtkGetVector3Macro(TipInTool, double);      ///< r (mm, tool frame)
  vtkGetVector3Macro(PivotInTracker, double); ///< p (mm, MT)
  vtkGetObjectMacro(TipToTool, vtkMatrix4x4); ///< T_ToolTip^Tool
  vtkGetMacro(RMSErrorMm, double);
  vtkGetMacro(MeanErrorMm, double);
  vtkGetMacro(MaxErrorMm, double);
  vtkGetMacro(RotationSpreadDeg, double);
  vtkGetMacro(PosesUsed, int);
  /// Per pose residual ||R_k r + t_k - p|| (mm) and the rejected poses' indices.
  void GetResiduals(vtkDoubleArray* out);
  void GetOutliers(vtkIntArray* out);

protected:
  vtkMTFNPivotCalibration();
  ~vtkMTFNPivotCalibration() override;

  int MinimumNumberOfPoses = 10;
  double MinimumRotationSpreadDeg = 15;
  double MaximumRMSErrorMm = 2;
  bool RemoveOutliers = true;
  double TipInTool[3] = {0, 0, 0};
  double PivotInTracker[3] = {0, 0, 0};
  vtkMatrix4x4* TipToTool = nullptr;
  double RMSErrorMm = 0, MeanErrorMm = 0, MaxErrorMm = 0, RotationSpreadDeg = 0;
  int PosesUsed = 0;

private:
  vtkMTFNPivotCalibration(const vtkMTFNPivotCalibration&) = delete;
  void operator=(const vtkMTFNPivotCalibration&) = delete;
  struct Internals;
  std::unique_ptr<Internals> Internal;
};
