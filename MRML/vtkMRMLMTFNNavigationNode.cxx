#include "vtkMRMLMTFNNavigationNode.h"

#include "vtkMRMLMTFNCalibrationNode.h"
#include "vtkMRMLMTFNRegistrationNode.h"

#include <vtkMRMLTransformNode.h>
#include <vtkMRMLVolumeNode.h>
#include <vtkObjectFactory.h>

#include <cstring>

vtkMRMLNodeNewMacro(vtkMRMLMTFNNavigationNode);

namespace {
const char* const kImageReferenceRole = "imageReference";
const char* const kCTRole = "ct";
const char* const kTargetRole = "target";
const char* const kToolTransformRole = "toolTransform";
const char* const kCalibrationRole = "calibration";
const char* const kRegistrationRole = "registration";
const char* const kModeNames[] = {"2D", "3D"};
} // namespace

vtkMRMLMTFNNavigationNode::vtkMRMLMTFNNavigationNode() = default;
vtkMRMLMTFNNavigationNode::~vtkMRMLMTFNNavigationNode() = default;

const char* vtkMRMLMTFNNavigationNode::GetModeAsString(int mode) {
  return mode >= 0 && mode < Mode_Last ? kModeNames[mode] : "";
}

int vtkMRMLMTFNNavigationNode::GetModeFromString(const char* name) {
  for (int i = 0; name && i < Mode_Last; ++i)
    if (!strcmp(kModeNames[i], name)) return i;
  return -1;
}

void vtkMRMLMTFNNavigationNode::ReadXMLAttributes(const char** atts) {
  MRMLNodeModifyBlocker blocker(this);
  Superclass::ReadXMLAttributes(atts);
  vtkMRMLReadXMLBeginMacro(atts);
  vtkMRMLReadXMLEnumMacro(mode, Mode);
  vtkMRMLReadXMLStdStringMacro(imageReferenceDeviceName, ImageReferenceDeviceName);
  vtkMRMLReadXMLStdStringMacro(needleDeviceName, NeedleDeviceName);
  vtkMRMLReadXMLEndMacro();
}

void vtkMRMLMTFNNavigationNode::WriteXML(ostream& of, int nIndent) {
  Superclass::WriteXML(of, nIndent);
  vtkMRMLWriteXMLBeginMacro(of);
  vtkMRMLWriteXMLEnumMacro(mode, Mode);
  vtkMRMLWriteXMLStdStringMacro(imageReferenceDeviceName, ImageReferenceDeviceName);
  vtkMRMLWriteXMLStdStringMacro(needleDeviceName, NeedleDeviceName);
  vtkMRMLWriteXMLEndMacro();
}

void vtkMRMLMTFNNavigationNode::CopyContent(vtkMRMLNode* anode, bool deepCopy /*=true*/) {
  MRMLNodeModifyBlocker blocker(this);
  Superclass::CopyContent(anode, deepCopy);
  vtkMRMLCopyBeginMacro(anode);
  vtkMRMLCopyEnumMacro(Mode);
  vtkMRMLCopyStdStringMacro(ImageReferenceDeviceName);
  vtkMRMLCopyStdStringMacro(NeedleDeviceName);
  vtkMRMLCopyEndMacro();
}

void vtkMRMLMTFNNavigationNode::PrintSelf(ostream& os, vtkIndent indent) {
  Superclass::PrintSelf(os, indent);
  vtkMRMLPrintBeginMacro(os, indent);
  vtkMRMLPrintEnumMacro(Mode);
  vtkMRMLPrintStdStringMacro(ImageReferenceDeviceName);
  vtkMRMLPrintStdStringMacro(NeedleDeviceName);
  vtkMRMLPrintEndMacro();
}

vtkMRMLVolumeNode* vtkMRMLMTFNNavigationNode::GetImageReferenceVolumeNode() {
  return vtkMRMLVolumeNode::SafeDownCast(this->GetNodeReference(kImageReferenceRole));
}
void vtkMRMLMTFNNavigationNode::SetAndObserveImageReferenceVolumeNodeID(const char* id) {
  this->SetAndObserveNodeReferenceID(kImageReferenceRole, id);
}
vtkMRMLVolumeNode* vtkMRMLMTFNNavigationNode::GetCTVolumeNode() {
  return vtkMRMLVolumeNode::SafeDownCast(this->GetNodeReference(kCTRole));
}
void vtkMRMLMTFNNavigationNode::SetAndObserveCTVolumeNodeID(const char* id) {
  this->SetAndObserveNodeReferenceID(kCTRole, id);
}
vtkMRMLNode* vtkMRMLMTFNNavigationNode::GetTargetNode() { return this->GetNodeReference(kTargetRole); }
void vtkMRMLMTFNNavigationNode::SetAndObserveTargetNodeID(const char* id) {
  this->SetAndObserveNodeReferenceID(kTargetRole, id);
}
int vtkMRMLMTFNNavigationNode::GetNumberOfToolTransformNodes() {
  return this->GetNumberOfNodeReferences(kToolTransformRole);
}
vtkMRMLTransformNode* vtkMRMLMTFNNavigationNode::GetNthToolTransformNode(int n) {
  return vtkMRMLTransformNode::SafeDownCast(this->GetNthNodeReference(kToolTransformRole, n));
}
void vtkMRMLMTFNNavigationNode::AddAndObserveToolTransformNodeID(const char* id) {
  this->AddAndObserveNodeReferenceID(kToolTransformRole, id);
}
void vtkMRMLMTFNNavigationNode::RemoveAllToolTransformNodeIDs() { this->RemoveNodeReferenceIDs(kToolTransformRole); }
vtkMRMLMTFNCalibrationNode* vtkMRMLMTFNNavigationNode::GetCalibrationNode() {
  return vtkMRMLMTFNCalibrationNode::SafeDownCast(this->GetNodeReference(kCalibrationRole));
}
void vtkMRMLMTFNNavigationNode::SetAndObserveCalibrationNodeID(const char* id) {
  this->SetAndObserveNodeReferenceID(kCalibrationRole, id);
}
vtkMRMLMTFNRegistrationNode* vtkMRMLMTFNNavigationNode::GetRegistrationNode() {
  return vtkMRMLMTFNRegistrationNode::SafeDownCast(this->GetNodeReference(kRegistrationRole));
}
void vtkMRMLMTFNNavigationNode::SetAndObserveRegistrationNodeID(const char* id) {
  this->SetAndObserveNodeReferenceID(kRegistrationRole, id);
}
