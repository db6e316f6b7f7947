#ifndef __vtkMRMLMTFNNavigationNode_h
#define __vtkMRMLMTFNNavigationNode_h
// What a navigation session works on, in the scene: references to the live fluoro image
// (the volume OpenIGTLink names Image_Reference), the tracked tools' transform nodes
// (NeedleToTracker, StylusToTracker, ...), the CT, the target, and the calibration and
// registration nodes in use; the OpenIGTLink device names it looks for; the view mode.
#include "vtkSlicerMTFluoroNavEngineModuleMRMLExport.h"

#include <vtkMRMLNode.h>

#include <string>

class vtkMRMLMTFNCalibrationNode;
class vtkMRMLMTFNRegistrationNode;
class vtkMRMLTransformNode;
class vtkMRMLVolumeNode;

class VTK_SLICER_MTFLUORONAVENGINE_MODULE_MRML_EXPORT vtkMRMLMTFNNavigationNode : public vtkMRMLNode {
public:
  static vtkMRMLMTFNNavigationNode* New();
  vtkTypeMacro(vtkMRMLMTFNNavigationNode, vtkMRMLNode);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  vtkMRMLNode* CreateNodeInstance() override;
  const char* GetNodeTagName() override { return "MTFNNavigation"; }
  void ReadXMLAttributes(const char** atts) override;
  void WriteXML(ostream& of, int indent) override;
  vtkMRMLCopyContentMacro(vtkMRMLMTFNNavigationNode);

  /// 2D: the needle drawn over the fluoro image; 3D: the tool in the CT through the
  /// transform hierarchy Tool -> Tracker -> FG -> Patient.
  enum Mode { Mode2D = 0, Mode3D, Mode_Last };
  vtkSetClampMacro(Mode, int, 0, Mode_Last - 1);
  vtkGetMacro(Mode, int);
  static const char* GetModeAsString(int mode);
  static int GetModeFromString(const char* name); ///< -1 when unknown

  /// OpenIGTLink device names (Plus conventions) of the fluoro image and of the needle.
  vtkSetMacro(ImageReferenceDeviceName, std::string);
  vtkGetMacro(ImageReferenceDeviceName, std::string);
  vtkSetMacro(NeedleDeviceName, std::string);
  vtkGetMacro(NeedleDeviceName, std::string);

  /// The live fluoro image (role "imageReference").
  vtkMRMLVolumeNode* GetImageReferenceVolumeNode();
  void SetAndObserveImageReferenceVolumeNodeID(const char* id);
  /// The patient CT (role "ct").
  vtkMRMLVolumeNode* GetCTVolumeNode();
  void SetAndObserveCTVolumeNodeID(const char* id);
  /// The target (role "target"): any node (a markups point list in Slicer).
  vtkMRMLNode* GetTargetNode();
  void SetAndObserveTargetNodeID(const char* id);
  /// The tracked tools' transforms (role "toolTransform", several).
  int GetNumberOfToolTransformNodes();
  vtkMRMLTransformNode* GetNthToolTransformNode(int n);
  void AddAndObserveToolTransformNodeID(const char* id);
  void RemoveAllToolTransformNodeIDs();
  /// The calibration and registration in use (roles "calibration", "registration").
  vtkMRMLMTFNCalibrationNode* GetCalibrationNode();
  void SetAndObserveCalibrationNodeID(const char* id);
  vtkMRMLMTFNRegistrationNode* GetRegistrationNode();
  void SetAndObserveRegistrationNodeID(const char* id);

protected:
  vtkMRMLMTFNNavigationNode();
  ~vtkMRMLMTFNNavigationNode() override;
  vtkMRMLMTFNNavigationNode(const vtkMRMLMTFNNavigationNode&) = delete;
  void operator=(const vtkMRMLMTFNNavigationNode&) = delete;

  int Mode = Mode2D;
  std::string ImageReferenceDeviceName = "Image_Reference";
  std::string NeedleDeviceName = "NeedleToTracker";
};

#endif
