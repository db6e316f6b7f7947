#ifndef __vtkMRMLMTFNRegistrationNode_h
#define __vtkMRMLMTFNRegistrationNode_h
// One fluoro-CT registration in the scene: its parameters (method, pyramid levels, the coarse
// stage's search bounds), a reference to the transform node holding the result, and the
// result's quality (status, similarity cost, evaluations, flags), with the names result.json
// uses (Docs/Registration.md). The result transform holds T_Patient^Source; shown in
// Slicer it is conjugated to RAS by whoever fills it (Docs/Conventions.md).
#include "vtkSlicerMTFluoroNavEngineModuleMRMLExport.h"

#include <vtkMRMLNode.h>

#include <string>
#include <vector>

class vtkMRMLTransformNode;

class VTK_SLICER_MTFLUORONAVENGINE_MODULE_MRML_EXPORT vtkMRMLMTFNRegistrationNode : public vtkMRMLNode {
public:
  static vtkMRMLMTFNRegistrationNode* New();
  vtkTypeMacro(vtkMRMLMTFNRegistrationNode, vtkMRMLNode);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  vtkMRMLNode* CreateNodeInstance() override;
  const char* GetNodeTagName() override { return "MTFNRegistration"; }
  void ReadXMLAttributes(const char** atts) override;
  void WriteXML(ostream& of, int indent) override;
  vtkMRMLCopyContentMacro(vtkMRMLMTFNRegistrationNode);

  /// result.json's "method": two-level intensity registration ("ours"), the nominal-angle
  /// baseline ("naive"), the pose with a stored correction ("pose-only"), the pose alone ("pose").
  enum Method { MethodOurs = 0, MethodNaive, MethodPoseOnly, MethodPose, Method_Last };
  vtkSetClampMacro(Method, int, 0, Method_Last - 1);
  vtkGetMacro(Method, int);
  static const char* GetMethodAsString(int method);
  static int GetMethodFromString(const char* name); ///< -1 when unknown

  /// result.json's "status"; None: not run yet.
  enum Status { StatusNone = 0, StatusOk, StatusFlagged, StatusFallbackNaive, StatusFailed, Status_Last };
  vtkSetClampMacro(Status, int, 0, Status_Last - 1);
  vtkGetMacro(Status, int);
  static const char* GetStatusAsString(int status);
  static int GetStatusFromString(const char* name); ///< -1 when unknown

  /// Pyramid levels k of the coarse (CMA-ES) and fine (BOBYQA) stages (defaults 8 and 4).
  vtkSetMacro(CoarseLevel, int);
  vtkGetMacro(CoarseLevel, int);
  vtkSetMacro(FineLevel, int);
  vtkGetMacro(FineLevel, int);
  /// The coarse stage's search half-widths about the initial pose: rotations (deg, about the
  /// Source x, y, z axes) and translations (mm, Source x, y and depth z).
  vtkSetVector3Macro(RotationBoundsDeg, double);
  vtkGetVector3Macro(RotationBoundsDeg, double);
  vtkSetVector3Macro(TranslationBoundsMm, double);
  vtkGetVector3Macro(TranslationBoundsMm, double);

  /// Quality of the last result: the similarity cost (lower is better), evaluations, the
  /// pose's reprojection RMS (px), and the flags (result.json's names).
  vtkSetMacro(SimilarityCost, double);
  vtkGetMacro(SimilarityCost, double);
  vtkSetMacro(Evaluations, int);
  vtkGetMacro(Evaluations, int);
  vtkSetMacro(ReprojectionRMSPx, double);
  vtkGetMacro(ReprojectionRMSPx, double);
  void SetFlags(const std::vector<std::string>& flags);
  std::vector<std::string> GetFlags() const { return this->Flags; }
  void AddFlag(const std::string& flag);
  void ClearFlags();
  int GetNumberOfFlags() const { return static_cast<int>(this->Flags.size()); }
  const char* GetNthFlag(int n) const;

  /// The transform node that receives T_Patient^Source (reference role "resultTransform").
  vtkMRMLTransformNode* GetResultTransformNode();
  void SetAndObserveResultTransformNodeID(const char* id);
  static const char* GetResultTransformReferenceRole() { return "resultTransform"; }

protected:
  vtkMRMLMTFNRegistrationNode();
  ~vtkMRMLMTFNRegistrationNode() override;
  vtkMRMLMTFNRegistrationNode(const vtkMRMLMTFNRegistrationNode&) = delete;
  void operator=(const vtkMRMLMTFNRegistrationNode&) = delete;

  int Method = MethodOurs;
  int Status = StatusNone;
  int CoarseLevel = 8;
  int FineLevel = 4;
  double RotationBoundsDeg[3] = {12, 12, 12};
  double TranslationBoundsMm[3] = {20, 20, 20};
  double SimilarityCost = 0;
  int Evaluations = 0;
  double ReprojectionRMSPx = 0;
  std::vector<std::string> Flags;
};

#endif
