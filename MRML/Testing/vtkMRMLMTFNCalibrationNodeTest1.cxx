// The calibration node: Slicer's basic MRML method checks, and a .mrml round trip that keeps
// every value exactly (matrices at full precision), and a malformed matrix refused.
#include "vtkMRMLMTFNTestSupport.h"

#include <vtkMRMLCoreTestingMacros.h>
#include <vtkMatrix4x4.h>
#include <vtkNew.h>
#include <vtkTestingOutputWindow.h>

int vtkMRMLMTFNCalibrationNodeTest1(int argc, char* argv[]) {
  vtkNew<vtkMRMLMTFNCalibrationNode> node1;
  EXERCISE_ALL_BASIC_MRML_METHODS(node1.GetPointer());

  auto scene = mtfnNewScene();
  auto* node = vtkMRMLMTFNCalibrationNode::SafeDownCast(scene->AddNewNodeByClass("vtkMRMLMTFNCalibrationNode"));
  CHECK_NOT_NULL(node);
  CHECK_BOOL(node->GetFGToSourceValid(), false);
  node->SetImageSize(1024, 960);
  node->SetPixelSpacing(0.3 + 1.0 / 3e4, 0.31);
  node->SetSID(1100.0 / 3.0);
  node->SetPrincipalPoint(511.25, 479.75);
  node->PrincipalPointSetOn();
  // Values that six significant digits would not keep.
  vtkNew<vtkMatrix4x4> T;
  T->SetElement(0, 0, 0.99999998765432101);
  T->SetElement(0, 3, 612.34567890123456);
  T->SetElement(1, 3, -1.0 / 7.0);
  node->SetFGToSource(T);
  vtkNew<vtkMatrix4x4> P;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) P->SetElement(r, c, 1000.0 * r + c + 1.0 / 3.0);
  P->SetElement(3, 0, 42); // not part of P: the node keeps row 3 at (0, 0, 0, 1)
  node->SetProjectionMatrix(P);
  CHECK_DOUBLE(node->GetProjectionMatrix()->GetElement(3, 0), 0.0);
  vtkNew<vtkMatrix4x4> M;
  M->SetElement(2, 3, 25.125);
  node->SetTrackerToFG(M);
  node->SetTrackerCalibrationFREMm(0.4321);
  node->SetTrackerCalibrationPointCount(13);

  auto read = mtfnWriteAndReadBack(scene, mtfnTestDir(argc, argv) + "vtkMRMLMTFNCalibrationNodeTest1.mrml");
  CHECK_NOT_NULL(read.GetPointer());
  auto* back = vtkMRMLMTFNCalibrationNode::SafeDownCast(read->GetFirstNodeByClass("vtkMRMLMTFNCalibrationNode"));
  CHECK_NOT_NULL(back);
  CHECK_INT(back->GetImageSize()[0], 1024);
  CHECK_INT(back->GetImageSize()[1], 960);
  CHECK_DOUBLE(back->GetPixelSpacing()[0], 0.3 + 1.0 / 3e4);
  CHECK_DOUBLE(back->GetPixelSpacing()[1], 0.31);
  CHECK_DOUBLE(back->GetSID(), 1100.0 / 3.0);
  CHECK_DOUBLE(back->GetPrincipalPoint()[0], 511.25);
  CHECK_BOOL(back->GetPrincipalPointSet(), true);
  CHECK_BOOL(back->GetFGToSourceValid(), true);
  CHECK_BOOL(back->GetProjectionValid(), true);
  CHECK_BOOL(back->GetTrackerToFGValid(), true);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) {
      CHECK_DOUBLE(back->GetFGToSource()->GetElement(r, c), T->GetElement(r, c));
      CHECK_DOUBLE(back->GetProjectionMatrix()->GetElement(r, c), node->GetProjectionMatrix()->GetElement(r, c));
      CHECK_DOUBLE(back->GetTrackerToFG()->GetElement(r, c), M->GetElement(r, c));
    }
  CHECK_DOUBLE(back->GetTrackerCalibrationFREMm(), 0.4321);
  CHECK_INT(back->GetTrackerCalibrationPointCount(), 13);

  // A malformed matrix attribute is reported and leaves the matrix as it was.
  vtkNew<vtkMRMLMTFNCalibrationNode> bad;
  const char* atts[] = {"fgToSource", "1 0 0 0 0 1 0 0 0 0 1", nullptr};
  TESTING_OUTPUT_ASSERT_ERRORS_BEGIN();
  bad->ReadXMLAttributes(atts);
  TESTING_OUTPUT_ASSERT_ERRORS_END();
  CHECK_DOUBLE(bad->GetFGToSource()->GetElement(0, 0), 1.0);
  CHECK_DOUBLE(bad->GetFGToSource()->GetElement(3, 3), 1.0);
  const char* nonFinite[] = {"trackerToFG", "1 0 0 nan 0 1 0 0 0 0 1 0 0 0 0 1", nullptr};
  TESTING_OUTPUT_ASSERT_ERRORS_BEGIN();
  bad->ReadXMLAttributes(nonFinite);
  TESTING_OUTPUT_ASSERT_ERRORS_END();
  CHECK_DOUBLE(bad->GetTrackerToFG()->GetElement(0, 3), 0.0);
  return EXIT_SUCCESS;
}
