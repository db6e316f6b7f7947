#ifndef __vtkSlicerMTFluoroNavEngineLogic_h
#define __vtkSlicerMTFluoroNavEngineLogic_h
// The logic of the hidden module MTFluoroNavEngine: registers the MTFluoroNav MRML nodes and
// moves results between the engine's objects (the vtkMTFN classes) and those nodes, so the
// scripted panel and Slicer's console share one place that knows both.
#include "vtkSlicerMTFluoroNavEngineModuleLogicExport.h"

#include <vtkSlicerModuleLogic.h>

class vtkMRMLMTFNCalibrationNode;
class vtkMRMLMTFNRegistrationNode;
class vtkMTFNCArmCamera;
class vtkMTFNCArmPoseEstimator;
class vtkMTFNRegistration;
class vtkMTFNTrackerCalibration;

class VTK_SLICER_MTFLUORONAVENGINE_MODULE_LOGIC_EXPORT vtkSlicerMTFluoroNavEngineLogic : public vtkSlicerModuleLogic {
public:
  static vtkSlicerMTFluoroNavEngineLogic* New();
  vtkTypeMacro(vtkSlicerMTFluoroNavEngineLogic, vtkSlicerModuleLogic);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  /// The calibration node's intrinsics as an engine camera. False without a node.
  bool GetCamera(vtkMRMLMTFNCalibrationNode* calibration, vtkMTFNCArmCamera* camera);
  /// Store the intrinsics of `camera` in the node.
  void SetCamera(vtkMRMLMTFNCalibrationNode* calibration, vtkMTFNCArmCamera* camera);
  /// Store a shot's pose (P and T_FG^Source) in the node. False when the estimator has no
  /// result (its last Estimate() failed).
  bool SetShotPose(vtkMRMLMTFNCalibrationNode* calibration, vtkMTFNCArmPoseEstimator* pose);
  /// Store a tracker calibration (T_MT^FG, FRE, point count) in the node.
  bool SetTrackerCalibration(vtkMRMLMTFNCalibrationNode* calibration, vtkMTFNTrackerCalibration* fit);
  /// Store a registration's result in the node (status, cost, evaluations) and its
  /// T_Patient^Source in the node's result transform (created when the node has none).
  bool SetRegistrationResult(vtkMRMLMTFNRegistrationNode* node, vtkMTFNRegistration* registration);

protected:
  vtkSlicerMTFluoroNavEngineLogic();
  ~vtkSlicerMTFluoroNavEngineLogic() override;

  void RegisterNodes() override;
  void SetMRMLSceneInternal(vtkMRMLScene* newScene) override;

private:
  vtkSlicerMTFluoroNavEngineLogic(const vtkSlicerMTFluoroNavEngineLogic&) = delete;
  void operator=(const vtkSlicerMTFluoroNavEngineLogic&) = delete;
};

#endif
