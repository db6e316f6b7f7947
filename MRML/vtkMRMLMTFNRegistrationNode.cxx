#include "vtkMRMLMTFNRegistrationNode.h"

#include <vtkMRMLTransformNode.h>
#include <vtkObjectFactory.h>
#include <vtksys/SystemTools.hxx>

#include <cstring>

vtkMRMLNodeNewMacro(vtkMRMLMTFNRegistrationNode);

vtkMRMLMTFNRegistrationNode::vtkMRMLMTFNRegistrationNode() = default;
vtkMRMLMTFNRegistrationNode::~vtkMRMLMTFNRegistrationNode() = default;

namespace {
const char* const kMethodNames[] = {"ours", "naive", "pose-only", "pose"};
const char* const kStatusNames[] = {"none", "ok", "flagged", "fallback_naive", "failed"};

template <size_t N>
int indexOf(const char* const (&names)[N], const char* name) {
  for (size_t i = 0; name && i < N; ++i)
    if (!strcmp(names[i], name)) return static_cast<int>(i);
  return -1;
}
} // namespace

const char* vtkMRMLMTFNRegistrationNode::GetMethodAsString(int method) {
  return method >= 0 && method < Method_Last ? kMethodNames[method] : "";
}
int vtkMRMLMTFNRegistrationNode::GetMethodFromString(const char* name) { return indexOf(kMethodNames, name); }
const char* vtkMRMLMTFNRegistrationNode::GetStatusAsString(int status) {
  return status >= 0 && status < Status_Last ? kStatusNames[status] : "";
}
int vtkMRMLMTFNRegistrationNode::GetStatusFromString(const char* name) { return indexOf(kStatusNames, name); }

void vtkMRMLMTFNRegistrationNode::ReadXMLAttributes(const char** atts) {
  MRMLNodeModifyBlocker blocker(this);
  Superclass::ReadXMLAttributes(atts);
  vtkMRMLReadXMLBeginMacro(atts);
  vtkMRMLReadXMLEnumMacro(method, Method);
  vtkMRMLReadXMLEnumMacro(status, Status);
  vtkMRMLReadXMLIntMacro(coarseLevel, CoarseLevel);
  vtkMRMLReadXMLIntMacro(fineLevel, FineLevel);
  vtkMRMLReadXMLVectorMacro(rotationBoundsDeg, RotationBoundsDeg, double, 3);
  vtkMRMLReadXMLVectorMacro(translationBoundsMm, TranslationBoundsMm, double, 3);
  vtkMRMLReadXMLFloatMacro(similarityCost, SimilarityCost);
  vtkMRMLReadXMLIntMacro(evaluations, Evaluations);
  vtkMRMLReadXMLFloatMacro(reprojectionRMSPx, ReprojectionRMSPx);
  // Not vtkMRMLReadXMLStdStringVectorMacro: it reads an empty attribute as one empty flag.
  if (!strcmp(xmlReadAttName, "flags")) {
    std::vector<std::string> flags;
    if (*xmlReadAttValue)
      for (std::string f : vtksys::SystemTools::SplitString(xmlReadAttValue, ';')) {
        vtksys::SystemTools::ReplaceString(f, "%3B", ";");
        vtksys::SystemTools::ReplaceString(f, "%25", "%");
        flags.push_back(f);
      }
    this->SetFlags(flags);
  }
  vtkMRMLReadXMLEndMacro();
}

void vtkMRMLMTFNRegistrationNode::WriteXML(ostream& of, int nIndent) {
  Superclass::WriteXML(of, nIndent);
  const std::streamsize precision = of.precision(17); // costs and bounds as they are, restored below
  vtkMRMLWriteXMLBeginMacro(of);
  vtkMRMLWriteXMLEnumMacro(method, Method);
  vtkMRMLWriteXMLEnumMacro(status, Status);
  vtkMRMLWriteXMLIntMacro(coarseLevel, CoarseLevel);
  vtkMRMLWriteXMLIntMacro(fineLevel, FineLevel);
  vtkMRMLWriteXMLVectorMacro(rotationBoundsDeg, RotationBoundsDeg, double, 3);
  vtkMRMLWriteXMLVectorMacro(translationBoundsMm, TranslationBoundsMm, double, 3);
  vtkMRMLWriteXMLFloatMacro(similarityCost, SimilarityCost);
  vtkMRMLWriteXMLIntMacro(evaluations, Evaluations);
  vtkMRMLWriteXMLFloatMacro(reprojectionRMSPx, ReprojectionRMSPx);
  vtkMRMLWriteXMLStdStringVectorMacro(flags, Flags, std::vector);
  vtkMRMLWriteXMLEndMacro();
  of.precision(precision);
}

void vtkMRMLMTFNRegistrationNode::CopyContent(vtkMRMLNode* anode, bool deepCopy /*=true*/) {
  MRMLNodeModifyBlocker blocker(this);
  Superclass::CopyContent(anode, deepCopy);
  vtkMRMLCopyBeginMacro(anode);
  vtkMRMLCopyEnumMacro(Method);
  vtkMRMLCopyEnumMacro(Status);
  vtkMRMLCopyIntMacro(CoarseLevel);
  vtkMRMLCopyIntMacro(FineLevel);
  vtkMRMLCopyVectorMacro(RotationBoundsDeg, double, 3);
  vtkMRMLCopyVectorMacro(TranslationBoundsMm, double, 3);
  vtkMRMLCopyFloatMacro(SimilarityCost);
  vtkMRMLCopyIntMacro(Evaluations);
  vtkMRMLCopyFloatMacro(ReprojectionRMSPx);
  vtkMRMLCopyStdStringVectorMacro(Flags);
  vtkMRMLCopyEndMacro();
}

void vtkMRMLMTFNRegistrationNode::PrintSelf(ostream& os, vtkIndent indent) {
  Superclass::PrintSelf(os, indent);
  vtkMRMLPrintBeginMacro(os, indent);
  vtkMRMLPrintEnumMacro(Method);
  vtkMRMLPrintEnumMacro(Status);
  vtkMRMLPrintIntMacro(CoarseLevel);
  vtkMRMLPrintIntMacro(FineLevel);
  vtkMRMLPrintVectorMacro(RotationBoundsDeg, double, 3);
  vtkMRMLPrintVectorMacro(TranslationBoundsMm, double, 3);
  vtkMRMLPrintFloatMacro(SimilarityCost);
  vtkMRMLPrintIntMacro(Evaluations);
  vtkMRMLPrintFloatMacro(ReprojectionRMSPx);
  vtkMRMLPrintStdStringVectorMacro(Flags, std::vector);
  vtkMRMLPrintEndMacro();
}

void vtkMRMLMTFNRegistrationNode::SetFlags(const std::vector<std::string>& flags) {
  if (flags == this->Flags) return;
  this->Flags = flags;
  this->Modified();
}

void vtkMRMLMTFNRegistrationNode::AddFlag(const std::string& flag) {
  this->Flags.push_back(flag);
  this->Modified();
}

void vtkMRMLMTFNRegistrationNode::ClearFlags() {
  if (this->Flags.empty()) return;
  this->Flags.clear();
  this->Modified();
}

const char* vtkMRMLMTFNRegistrationNode::GetNthFlag(int n) const {
  return n >= 0 && n < static_cast<int>(this->Flags.size()) ? this->Flags[n].c_str() : nullptr;
}

vtkMRMLTransformNode* vtkMRMLMTFNRegistrationNode::GetResultTransformNode() {
  return vtkMRMLTransformNode::SafeDownCast(this->GetNodeReference(GetResultTransformReferenceRole()));
}

void vtkMRMLMTFNRegistrationNode::SetAndObserveResultTransformNodeID(const char* id) {
  this->SetAndObserveNodeReferenceID(GetResultTransformReferenceRole(), id);
}
