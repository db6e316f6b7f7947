#pragma once
// The tracker-to-frame calibration T_MT^FG ("TrackerToFG") from paired points: the stylus
// tip on each pyramid sphere in the tracker frame MT, and the same spheres in FG (mm). The
// engine checks the inter-point distances first (a point that looks wrong is named), then
// fits the rigid transform; a high FRE or a scale far from 1 is flagged, not refused.
#include "vtkMTFNModule.h"
#include "vtkMTFNObject.h"

#include <memory>

class vtkDoubleArray;
class vtkIntArray;
class vtkMatrix4x4;
class vtkPoints;
class vtkStringArray;

class VTKMTFN_EXPORT vtkMTFNTrackerCalibration : public vtkMTFNObject {
public:
  static vtkMTFNTrackerCalibration* New();
  vtkTypeMacro(vtkMTFNTrackerCalibration, vtkMTFNObject);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  /// Points in MT (mm), paired by index with the FG points.
  virtual void SetTrackerPoints(vtkPoints* points);
  vtkGetObjectMacro(TrackerPoints, vtkPoints);
  /// Points in FG (mm).
  virtual void SetFGPoints(vtkPoints* points);
  vtkGetObjectMacro(FGPoints, vtkPoints);
  /// Optional ids naming the pairs in messages (default 0, 1, ...).
  virtual void SetPointIds(vtkIntArray* ids);
  vtkGetObjectMacro(PointIds, vtkIntArray);
  /// A point whose median distance disagreement exceeds this is refused (mm; default 1).
  vtkSetMacro(DistanceToleranceMm, double);
  vtkGetMacro(DistanceToleranceMm, double);
  /// A larger FRE is flagged "fre_high" (mm; default 1).
  vtkSetMacro(MaxFREMm, double);
  vtkGetMacro(MaxFREMm, double);

  /// Fit. False for fewer than 3 pairs or mismatched counts (InputError), a failed distance
  /// check or degenerate (collinear) points (ProcessingError).
  bool Calibrate();

  vtkGetObjectMacro(TrackerToFG, vtkMatrix4x4); ///< T_MT^FG (mm)
  vtkGetMacro(FREMm, double);                   ///< RMS residual (mm)
  vtkGetMacro(LeaveOneOutTREMm, double);        ///< RMS leave-one-out error (mm), a TRE estimate
  vtkGetMacro(MaxDistanceDisagreementMm, double);
  /// ||T p_i - q_i|| per pair (mm).
  void GetResiduals(vtkDoubleArray* out);
  void GetFlags(vtkStringArray* out);

protected:
  vtkMTFNTrackerCalibration();
  ~vtkMTFNTrackerCalibration() override;

  vtkPoints* TrackerPoints = nullptr;
  vtkPoints* FGPoints = nullptr;
  vtkIntArray* PointIds = nullptr;
  double DistanceToleranceMm = 1.0;
  double MaxFREMm = 1.0;
  vtkMatrix4x4* TrackerToFG = nullptr;
  double FREMm = 0;
  double LeaveOneOutTREMm = 0;
  double MaxDistanceDisagreementMm = 0;

private:
  vtkMTFNTrackerCalibration(const vtkMTFNTrackerCalibration&) = delete;
  void operator=(const vtkMTFNTrackerCalibration&) = delete;
  struct Internals;
  std::unique_ptr<Internals> Internal;
};
