#include "vtkMRMLMTFNCalibrationNode.h"

#include "vtkMRMLMTFNMatrixXML.h"

#include <vtkMatrix4x4.h>
#include <vtkObjectFactory.h>

#include <cstring>
#include <utility>

vtkMRMLNodeNewMacro(vtkMRMLMTFNCalibrationNode);

vtkMRMLMTFNCalibrationNode::vtkMRMLMTFNCalibrationNode()
    : ProjectionMatrix(vtkMatrix4x4::New()), FGToSource(vtkMatrix4x4::New()), TrackerToFG(vtkMatrix4x4::New()) {}

vtkMRMLMTFNCalibrationNode::~vtkMRMLMTFNCalibrationNode() {
  this->ProjectionMatrix->Delete();
  this->FGToSource->Delete();
  this->TrackerToFG->Delete();
}

namespace {
// Matrices are written at full precision (vtkMRMLMTFNMatrixXML.h); P as its 3 rows.
struct MatrixAttribute {
  const char* name;
  int rows;
};
constexpr MatrixAttribute kProjection{"projectionMatrix", 3}, kFGToSource{"fgToSource", 4},
    kTrackerToFG{"trackerToFG", 4};
} // namespace

void vtkMRMLMTFNCalibrationNode::ReadXMLAttributes(const char** atts) {
  MRMLNodeModifyBlocker blocker(this);
  Superclass::ReadXMLAttributes(atts);
  vtkMRMLReadXMLBeginMacro(atts);
  vtkMRMLReadXMLVectorMacro(imageSize, ImageSize, int, 2);
  vtkMRMLReadXMLVectorMacro(pixelSpacing, PixelSpacing, double, 2);
  vtkMRMLReadXMLFloatMacro(sid, SID);
  vtkMRMLReadXMLVectorMacro(principalPoint, PrincipalPoint, double, 2);
  vtkMRMLReadXMLBooleanMacro(principalPointSet, PrincipalPointSet);
  vtkMRMLReadXMLBooleanMacro(projectionValid, ProjectionValid);
  vtkMRMLReadXMLBooleanMacro(fgToSourceValid, FGToSourceValid);
  vtkMRMLReadXMLBooleanMacro(trackerToFGValid, TrackerToFGValid);
  vtkMRMLReadXMLFloatMacro(trackerCalibrationFREMm, TrackerCalibrationFREMm);
  vtkMRMLReadXMLIntMacro(trackerCalibrationPointCount, TrackerCalibrationPointCount);
  for (const auto& [attribute, matrix] :
       {std::make_pair(kProjection, this->ProjectionMatrix), std::make_pair(kFGToSource, this->FGToSource),
        std::make_pair(kTrackerToFG, this->TrackerToFG)})
    if (!strcmp(xmlReadAttName, attribute.name) && !mtfnmrml::matrixFromString(xmlReadAttValue, matrix, attribute.rows))
      vtkErrorMacro("ReadXMLAttributes: " << attribute.name << " must hold " << 4 * attribute.rows << " numbers (got '"
                                          << xmlReadAttValue << "')");
  vtkMRMLReadXMLEndMacro();
}

void vtkMRMLMTFNCalibrationNode::WriteXML(ostream& of, int nIndent) {
  Superclass::WriteXML(of, nIndent);
  // Calibration values at full double precision (the stream's default, 6 digits, would move
  // an SID of 1100/3 mm by 3e-4 mm); the caller's precision is restored below.
  const std::streamsize precision = of.precision(17);
  vtkMRMLWriteXMLBeginMacro(of);
  vtkMRMLWriteXMLVectorMacro(imageSize, ImageSize, int, 2);
  vtkMRMLWriteXMLVectorMacro(pixelSpacing, PixelSpacing, double, 2);
  vtkMRMLWriteXMLFloatMacro(sid, SID);
  vtkMRMLWriteXMLVectorMacro(principalPoint, PrincipalPoint, double, 2);
  vtkMRMLWriteXMLBooleanMacro(principalPointSet, PrincipalPointSet);
  vtkMRMLWriteXMLBooleanMacro(projectionValid, ProjectionValid);
  vtkMRMLWriteXMLBooleanMacro(fgToSourceValid, FGToSourceValid);
  vtkMRMLWriteXMLBooleanMacro(trackerToFGValid, TrackerToFGValid);
  vtkMRMLWriteXMLFloatMacro(trackerCalibrationFREMm, TrackerCalibrationFREMm);
  vtkMRMLWriteXMLIntMacro(trackerCalibrationPointCount, TrackerCalibrationPointCount);
  vtkMRMLWriteXMLEndMacro();
  of << " " << kProjection.name << "=\"" << mtfnmrml::matrixToString(this->ProjectionMatrix, kProjection.rows) << "\"";
  of << " " << kFGToSource.name << "=\"" << mtfnmrml::matrixToString(this->FGToSource) << "\"";
  of << " " << kTrackerToFG.name << "=\"" << mtfnmrml::matrixToString(this->TrackerToFG) << "\"";
  of.precision(precision);
}

void vtkMRMLMTFNCalibrationNode::CopyContent(vtkMRMLNode* anode, bool deepCopy /*=true*/) {
  MRMLNodeModifyBlocker blocker(this);
  Superclass::CopyContent(anode, deepCopy);
  vtkMRMLCopyBeginMacro(anode);
  vtkMRMLCopyVectorMacro(ImageSize, int, 2);
  vtkMRMLCopyVectorMacro(PixelSpacing, double, 2);
  vtkMRMLCopyFloatMacro(SID);
  vtkMRMLCopyVectorMacro(PrincipalPoint, double, 2);
  vtkMRMLCopyBooleanMacro(PrincipalPointSet);
  vtkMRMLCopyOwnedMatrix4x4Macro(ProjectionMatrix);
  vtkMRMLCopyBooleanMacro(ProjectionValid);
  vtkMRMLCopyOwnedMatrix4x4Macro(FGToSource);
  vtkMRMLCopyBooleanMacro(FGToSourceValid);
  vtkMRMLCopyOwnedMatrix4x4Macro(TrackerToFG);
  vtkMRMLCopyBooleanMacro(TrackerToFGValid);
  vtkMRMLCopyFloatMacro(TrackerCalibrationFREMm);
  vtkMRMLCopyIntMacro(TrackerCalibrationPointCount);
  vtkMRMLCopyEndMacro();
}

void vtkMRMLMTFNCalibrationNode::PrintSelf(ostream& os, vtkIndent indent) {
  Superclass::PrintSelf(os, indent);
  vtkMRMLPrintBeginMacro(os, indent);
  vtkMRMLPrintVectorMacro(ImageSize, int, 2);
  vtkMRMLPrintVectorMacro(PixelSpacing, double, 2);
  vtkMRMLPrintFloatMacro(SID);
  vtkMRMLPrintVectorMacro(PrincipalPoint, double, 2);
  vtkMRMLPrintBooleanMacro(PrincipalPointSet);
  vtkMRMLPrintMatrix4x4Macro(ProjectionMatrix);
  vtkMRMLPrintBooleanMacro(ProjectionValid);
  vtkMRMLPrintMatrix4x4Macro(FGToSource);
  vtkMRMLPrintBooleanMacro(FGToSourceValid);
  vtkMRMLPrintMatrix4x4Macro(TrackerToFG);
  vtkMRMLPrintBooleanMacro(TrackerToFGValid);
  vtkMRMLPrintFloatMacro(TrackerCalibrationFREMm);
  vtkMRMLPrintIntMacro(TrackerCalibrationPointCount);
  vtkMRMLPrintEndMacro();
}

void vtkMRMLMTFNCalibrationNode::SetProjectionMatrix(vtkMatrix4x4* P) {
  if (!P) return;
  MRMLNodeModifyBlocker blocker(this);
  this->ProjectionMatrix->DeepCopy(P);
  this->ProjectionMatrix->SetElement(3, 0, 0);
  this->ProjectionMatrix->SetElement(3, 1, 0);
  this->ProjectionMatrix->SetElement(3, 2, 0);
  this->ProjectionMatrix->SetElement(3, 3, 1);
  this->ProjectionValid = true;
  this->Modified();
}

void vtkMRMLMTFNCalibrationNode::SetFGToSource(vtkMatrix4x4* T) {
  if (!T) return;
  MRMLNodeModifyBlocker blocker(this);
  this->FGToSource->DeepCopy(T);
  this->FGToSourceValid = true;
  this->Modified();
}

void vtkMRMLMTFNCalibrationNode::SetTrackerToFG(vtkMatrix4x4* T) {
  if (!T) return;
  MRMLNodeModifyBlocker blocker(this);
  this->TrackerToFG->DeepCopy(T);
  this->TrackerToFGValid = true;
  this->Modified();
}
