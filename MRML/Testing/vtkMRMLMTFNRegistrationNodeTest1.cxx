// The registration node: Slicer's basic MRML method checks; method, status, levels, bounds,
// quality and flags through a .mrml round trip; the result transform reference resolved in
// the read-back scene; unknown enum names refused.
#include "vtkMRMLMTFNTestSupport.h"

#include <vtkMRMLCoreTestingMacros.h>
#include <vtkMRMLLinearTransformNode.h>
#include <vtkNew.h>
#include <vtkTestingOutputWindow.h>

int vtkMRMLMTFNRegistrationNodeTest1(int argc, char* argv[]) {
  vtkNew<vtkMRMLMTFNRegistrationNode> node1;
  EXERCISE_ALL_BASIC_MRML_METHODS(node1.GetPointer());

  for (int m = 0; m < vtkMRMLMTFNRegistrationNode::Method_Last; ++m)
    CHECK_INT(vtkMRMLMTFNRegistrationNode::GetMethodFromString(vtkMRMLMTFNRegistrationNode::GetMethodAsString(m)), m);
  for (int s = 0; s < vtkMRMLMTFNRegistrationNode::Status_Last; ++s)
    CHECK_INT(vtkMRMLMTFNRegistrationNode::GetStatusFromString(vtkMRMLMTFNRegistrationNode::GetStatusAsString(s)), s);
  CHECK_STRING(vtkMRMLMTFNRegistrationNode::GetMethodAsString(vtkMRMLMTFNRegistrationNode::MethodPoseOnly),
               "pose-only");
  CHECK_INT(vtkMRMLMTFNRegistrationNode::GetStatusFromString("fallback_naive"),
            vtkMRMLMTFNRegistrationNode::StatusFallbackNaive);
  CHECK_INT(vtkMRMLMTFNRegistrationNode::GetMethodFromString("xreg"), -1);

  auto scene = mtfnNewScene();
  auto* node = vtkMRMLMTFNRegistrationNode::SafeDownCast(scene->AddNewNodeByClass("vtkMRMLMTFNRegistrationNode"));
  auto* result = vtkMRMLLinearTransformNode::SafeDownCast(scene->AddNewNodeByClass("vtkMRMLLinearTransformNode"));
  CHECK_NOT_NULL(node);
  CHECK_NOT_NULL(result);
  node->SetMethod(vtkMRMLMTFNRegistrationNode::MethodNaive);
  node->SetStatus(vtkMRMLMTFNRegistrationNode::StatusFlagged);
  node->SetCoarseLevel(4);
  node->SetFineLevel(2);
  node->SetRotationBoundsDeg(10, 11, 12.5);
  node->SetTranslationBoundsMm(15, 16, 40);
  node->SetSimilarityCost(-0.8125 - 1.0 / 3e5); // more digits than the stream default
  node->SetEvaluations(1234);
  node->SetReprojectionRMSPx(0.375);
  node->AddFlag("registration_suspect");
  node->AddFlag("odd;name%"); // the list separator and the escape character survive
  node->SetAndObserveResultTransformNodeID(result->GetID());
  CHECK_POINTER(node->GetResultTransformNode(), result);
  // A second node without flags: an empty list stays empty (not one empty flag).
  auto* empty = vtkMRMLMTFNRegistrationNode::SafeDownCast(scene->AddNewNodeByClass("vtkMRMLMTFNRegistrationNode"));
  empty->SetName("empty");

  auto read = mtfnWriteAndReadBack(scene, mtfnTestDir(argc, argv) + "vtkMRMLMTFNRegistrationNodeTest1.mrml");
  CHECK_NOT_NULL(read.GetPointer());
  auto* back = vtkMRMLMTFNRegistrationNode::SafeDownCast(read->GetNodeByID(node->GetID()));
  CHECK_NOT_NULL(back);
  CHECK_INT(back->GetMethod(), vtkMRMLMTFNRegistrationNode::MethodNaive);
  CHECK_INT(back->GetStatus(), vtkMRMLMTFNRegistrationNode::StatusFlagged);
  CHECK_INT(back->GetCoarseLevel(), 4);
  CHECK_INT(back->GetFineLevel(), 2);
  CHECK_DOUBLE(back->GetRotationBoundsDeg()[2], 12.5);
  CHECK_DOUBLE(back->GetTranslationBoundsMm()[2], 40);
  CHECK_DOUBLE(back->GetSimilarityCost(), -0.8125 - 1.0 / 3e5);
  CHECK_INT(back->GetEvaluations(), 1234);
  CHECK_DOUBLE(back->GetReprojectionRMSPx(), 0.375);
  CHECK_INT(back->GetNumberOfFlags(), 2);
  CHECK_STRING(back->GetNthFlag(0), "registration_suspect");
  CHECK_STRING(back->GetNthFlag(1), "odd;name%");
  CHECK_NULL(back->GetNthFlag(2));
  CHECK_NOT_NULL(back->GetResultTransformNode());
  CHECK_STRING(back->GetResultTransformNode()->GetID(), result->GetID());
  auto* emptyBack = vtkMRMLMTFNRegistrationNode::SafeDownCast(read->GetNodeByID(empty->GetID()));
  CHECK_NOT_NULL(emptyBack);
  CHECK_INT(emptyBack->GetNumberOfFlags(), 0);
  CHECK_INT(emptyBack->GetStatus(), vtkMRMLMTFNRegistrationNode::StatusNone);

  // An unknown method name is reported and leaves the method as it was.
  vtkNew<vtkMRMLMTFNRegistrationNode> bad;
  const char* atts[] = {"method", "xreg", nullptr};
  TESTING_OUTPUT_ASSERT_ERRORS_BEGIN();
  bad->ReadXMLAttributes(atts);
  TESTING_OUTPUT_ASSERT_ERRORS_END();
  CHECK_INT(bad->GetMethod(), vtkMRMLMTFNRegistrationNode::MethodOurs);
  return EXIT_SUCCESS;
}
