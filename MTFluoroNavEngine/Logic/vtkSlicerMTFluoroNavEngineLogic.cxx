#include "vtkSlicerMTFluoroNavEngineLogic.h"

#include "vtkMRMLMTFNCalibrationNode.h"
#include "vtkMRMLMTFNNavigationNode.h"
#include "vtkMRMLMTFNRegistrationNode.h"
#include "vtkMTFNCArmCamera.h"
#include "vtkMTFNCArmPoseEstimator.h"
#include "vtkMTFNRegistration.h"
#include "vtkMTFNTrackerCalibration.h"

#include <vtkMRMLLinearTransformNode.h>
#include <vtkMRMLScene.h>

#include <vtkIntArray.h>
#include <vtkMatrix4x4.h>
#include <vtkNew.h>
#include <vtkObjectFactory.h>
#include <vtkPoints.h>
#include <vtkSmartPointer.h>

vtkStandardNewMacro(vtkSlicerMTFluoroNavEngineLogic);

vtkSlicerMTFluoroNavEngineLogic::vtkSlicerMTFluoroNavEngineLogic() = default;
vtkSlicerMTFluoroNavEngineLogic::~vtkSlicerMTFluoroNavEngineLogic() = default;

void vtkSlicerMTFluoroNavEngineLogic::PrintSelf(ostream& os, vtkIndent indent) {
  this->Superclass::PrintSelf(os, indent);
}

void vtkSlicerMTFluoroNavEngineLogic::SetMRMLSceneInternal(vtkMRMLScene* newScene) {
  vtkNew<vtkIntArray> events;
  events->InsertNextValue(vtkMRMLScene::NodeAddedEvent);
  events->InsertNextValue(vtkMRMLScene::NodeRemovedEvent);
  events->InsertNextValue(vtkMRMLScene::EndBatchProcessEvent);
  this->SetAndObserveMRMLSceneEventsInternal(newScene, events.GetPointer());
}

void vtkSlicerMTFluoroNavEngineLogic::RegisterNodes() {
  vtkMRMLScene* scene = this->GetMRMLScene();
  if (!scene) {
    vtkErrorMacro("RegisterNodes: no scene");
    return;
  }
  scene->RegisterNodeClass(vtkSmartPointer<vtkMRMLMTFNCalibrationNode>::New());
  scene->RegisterNodeClass(vtkSmartPointer<vtkMRMLMTFNRegistrationNode>::New());
  scene->RegisterNodeClass(vtkSmartPointer<vtkMRMLMTFNNavigationNode>::New());
}

bool vtkSlicerMTFluoroNavEngineLogic::GetCamera(vtkMRMLMTFNCalibrationNode* calibration, vtkMTFNCArmCamera* camera) {
  if (!calibration || !camera) return false;
  camera->SetImageSize(calibration->GetImageSize()[0], calibration->GetImageSize()[1]);
  camera->SetPixelSpacing(calibration->GetPixelSpacing());
  camera->SetSID(calibration->GetSID());
  if (calibration->GetPrincipalPointSet())
    camera->SetPrincipalPoint(calibration->GetPrincipalPoint()[0], calibration->GetPrincipalPoint()[1]);
  else camera->UseImageCentre();
  return true;
}

void vtkSlicerMTFluoroNavEngineLogic::SetCamera(vtkMRMLMTFNCalibrationNode* calibration, vtkMTFNCArmCamera* camera) {
  if (!calibration || !camera) return;
  MRMLNodeModifyBlocker blocker(calibration);
  calibration->SetImageSize(camera->GetImageSize());
  calibration->SetPixelSpacing(camera->GetPixelSpacing());
  calibration->SetSID(camera->GetSID());
  calibration->SetPrincipalPoint(camera->GetPrincipalPoint());
  calibration->SetPrincipalPointSet(camera->GetPrincipalPointSet());
}

bool vtkSlicerMTFluoroNavEngineLogic::SetShotPose(vtkMRMLMTFNCalibrationNode* calibration,
                                                  vtkMTFNCArmPoseEstimator* pose) {
  if (!calibration || !pose || pose->GetLastErrorKind() != 0 || pose->GetNumberOfMatchedFiducials() == 0) return false;
  MRMLNodeModifyBlocker blocker(calibration);
  calibration->SetFGToSource(pose->GetFGToSource());
  calibration->SetProjectionMatrix(pose->GetProjectionMatrix());
  return true;
}

bool vtkSlicerMTFluoroNavEngineLogic::SetTrackerCalibration(vtkMRMLMTFNCalibrationNode* calibration,
                                                            vtkMTFNTrackerCalibration* fit) {
  if (!calibration || !fit || fit->GetLastErrorKind() != 0 || !fit->GetTrackerPoints()) return false;
  MRMLNodeModifyBlocker blocker(calibration);
  calibration->SetTrackerToFG(fit->GetTrackerToFG());
  calibration->SetTrackerCalibrationFREMm(fit->GetFREMm());
  calibration->SetTrackerCalibrationPointCount(static_cast<int>(fit->GetTrackerPoints()->GetNumberOfPoints()));
  return true;
}

bool vtkSlicerMTFluoroNavEngineLogic::SetRegistrationResult(vtkMRMLMTFNRegistrationNode* node,
                                                            vtkMTFNRegistration* registration) {
  if (!node || !registration) return false;
  MRMLNodeModifyBlocker blocker(node);
  if (registration->GetLastErrorKind() != 0) {
    node->SetStatus(vtkMRMLMTFNRegistrationNode::StatusFailed);
    return false;
  }
  node->SetMethod(vtkMRMLMTFNRegistrationNode::MethodOurs);
  node->SetStatus(vtkMRMLMTFNRegistrationNode::StatusOk);
  node->SetCoarseLevel(registration->GetCoarseLevel());
  node->SetFineLevel(registration->GetFineLevel());
  node->SetSimilarityCost(registration->GetCost());
  node->SetEvaluations(registration->GetEvaluations());
  vtkMRMLTransformNode* result = node->GetResultTransformNode();
  if (!result && this->GetMRMLScene()) {
    result = vtkMRMLTransformNode::SafeDownCast(
        this->GetMRMLScene()->AddNewNodeByClass("vtkMRMLLinearTransformNode", "PatientToSource"));
    node->SetAndObserveResultTransformNodeID(result->GetID());
  }
  // T_Patient^Source maps a patient space to the C-arm: stored as the engine has it, not
  // conjugated to RAS (Docs/Conventions.md: only patient-to-patient transforms are).
  if (result) result->SetMatrixTransformToParent(registration->GetPatientToSource());
  return true;
}
