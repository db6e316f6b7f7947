// The navigation node: Slicer's basic MRML method checks; every reference (fluoro volume,
// CT, target, several tool transforms, calibration and registration nodes) resolved after a
// .mrml round trip; mode and device names kept.
#include "vtkMRMLMTFNTestSupport.h"

#include <vtkMRMLCoreTestingMacros.h>
#include <vtkMRMLLinearTransformNode.h>
#include <vtkMRMLModelNode.h>
#include <vtkMRMLScalarVolumeNode.h>
#include <vtkNew.h>

int vtkMRMLMTFNNavigationNodeTest1(int argc, char* argv[]) {
  vtkNew<vtkMRMLMTFNNavigationNode> node1;
  EXERCISE_ALL_BASIC_MRML_METHODS(node1.GetPointer());
  CHECK_STD_STRING(node1->GetImageReferenceDeviceName(), "Image_Reference");
  CHECK_INT(vtkMRMLMTFNNavigationNode::GetModeFromString("3D"), vtkMRMLMTFNNavigationNode::Mode3D);

  auto scene = mtfnNewScene();
  auto* node = vtkMRMLMTFNNavigationNode::SafeDownCast(scene->AddNewNodeByClass("vtkMRMLMTFNNavigationNode"));
  auto* fluoro = scene->AddNewNodeByClass("vtkMRMLScalarVolumeNode", "Image_Reference");
  auto* ct = scene->AddNewNodeByClass("vtkMRMLScalarVolumeNode", "CT");
  auto* target = scene->AddNewNodeByClass("vtkMRMLModelNode", "Target");
  auto* needle = scene->AddNewNodeByClass("vtkMRMLLinearTransformNode", "NeedleToTracker");
  auto* stylus = scene->AddNewNodeByClass("vtkMRMLLinearTransformNode", "StylusToTracker");
  auto* calibration = scene->AddNewNodeByClass("vtkMRMLMTFNCalibrationNode");
  auto* registration = scene->AddNewNodeByClass("vtkMRMLMTFNRegistrationNode");
  CHECK_NOT_NULL(node);
  node->SetMode(vtkMRMLMTFNNavigationNode::Mode3D);
  node->SetNeedleDeviceName("BiopsyNeedleToTracker");
  node->SetAndObserveImageReferenceVolumeNodeID(fluoro->GetID());
  node->SetAndObserveCTVolumeNodeID(ct->GetID());
  node->SetAndObserveTargetNodeID(target->GetID());
  node->AddAndObserveToolTransformNodeID(needle->GetID());
  node->AddAndObserveToolTransformNodeID(stylus->GetID());
  node->SetAndObserveCalibrationNodeID(calibration->GetID());
  node->SetAndObserveRegistrationNodeID(registration->GetID());
  CHECK_INT(node->GetNumberOfToolTransformNodes(), 2);
  CHECK_POINTER(node->GetNthToolTransformNode(1), stylus);
  CHECK_POINTER(node->GetCTVolumeNode(), ct);

  auto read = mtfnWriteAndReadBack(scene, mtfnTestDir(argc, argv) + "vtkMRMLMTFNNavigationNodeTest1.mrml");
  CHECK_NOT_NULL(read.GetPointer());
  auto* back = vtkMRMLMTFNNavigationNode::SafeDownCast(read->GetFirstNodeByClass("vtkMRMLMTFNNavigationNode"));
  CHECK_NOT_NULL(back);
  CHECK_INT(back->GetMode(), vtkMRMLMTFNNavigationNode::Mode3D);
  CHECK_STD_STRING(back->GetNeedleDeviceName(), "BiopsyNeedleToTracker");
  CHECK_STD_STRING(back->GetImageReferenceDeviceName(), "Image_Reference");
  CHECK_NOT_NULL(back->GetImageReferenceVolumeNode());
  CHECK_STRING(back->GetImageReferenceVolumeNode()->GetName(), "Image_Reference");
  CHECK_STRING(back->GetCTVolumeNode()->GetName(), "CT");
  CHECK_NOT_NULL(back->GetTargetNode());
  CHECK_STRING(back->GetTargetNode()->GetName(), "Target");
  CHECK_INT(back->GetNumberOfToolTransformNodes(), 2);
  CHECK_STRING(back->GetNthToolTransformNode(0)->GetName(), "NeedleToTracker");
  CHECK_STRING(back->GetNthToolTransformNode(1)->GetName(), "StylusToTracker");
  CHECK_NOT_NULL(back->GetCalibrationNode());
  CHECK_NOT_NULL(back->GetRegistrationNode());
  CHECK_STRING(back->GetRegistrationNode()->GetID(), registration->GetID());
  back->RemoveAllToolTransformNodeIDs();
  CHECK_INT(back->GetNumberOfToolTransformNodes(), 0);
  return EXIT_SUCCESS;
}
