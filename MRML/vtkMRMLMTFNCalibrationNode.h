#ifndef __vtkMRMLMTFNCalibrationNode_h
#define __vtkMRMLMTFNCalibrationNode_h
// The calibration of one navigation set-up, stored in the scene: the C-arm's intrinsics
// (image size W x H px, pixel spacing mm per px at the detector, SID mm, principal point px;
// Docs/Conventions.md), the latest shot's projection matrix P (3 x 4, full-resolution
// pixels) and pose T_FG^Source ("FGToSource"), and the tracker calibration T_MT^FG
// ("TrackerToFG", MT = Plus's Tracker frame) with its fiducial registration error.
// All frames are the engine's (mm, no RAS conversion: none of them is a patient space).
#include "vtkSlicerMTFluoroNavEngineModuleMRMLExport.h"

#include <vtkMRMLNode.h>

class vtkMatrix4x4;

class VTK_SLICER_MTFLUORONAVENGINE_MODULE_MRML_EXPORT vtkMRMLMTFNCalibrationNode : public vtkMRMLNode {
public:
  static vtkMRMLMTFNCalibrationNode* New();
  vtkTypeMacro(vtkMRMLMTFNCalibrationNode, vtkMRMLNode);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  vtkMRMLNode* CreateNodeInstance() override;
  const char* GetNodeTagName() override { return "MTFNCalibration"; }
  void ReadXMLAttributes(const char** atts) override;
  void WriteXML(ostream& of, int indent) override;
  vtkMRMLCopyContentMacro(vtkMRMLMTFNCalibrationNode);

  /// Image size W x H (px).
  vtkSetVector2Macro(ImageSize, int);
  vtkGetVector2Macro(ImageSize, int);
  /// mm per image pixel at the detector plane (u, v).
  vtkSetVector2Macro(PixelSpacing, double);
  vtkGetVector2Macro(PixelSpacing, double);
  /// Source-to-image distance (mm).
  vtkSetMacro(SID, double);
  vtkGetMacro(SID, double);
  /// Principal point (px); used only when PrincipalPointSet, else the image centre.
  vtkSetVector2Macro(PrincipalPoint, double);
  vtkGetVector2Macro(PrincipalPoint, double);
  vtkSetMacro(PrincipalPointSet, bool);
  vtkGetMacro(PrincipalPointSet, bool);
  vtkBooleanMacro(PrincipalPointSet, bool);

  /// P = K [I|0] T_FG^Source of the latest shot in rows 0-2 (row 3 is (0, 0, 0, 1) and not
  /// part of P); meaningful only when ProjectionValid.
  vtkGetObjectMacro(ProjectionMatrix, vtkMatrix4x4);
  vtkSetMacro(ProjectionValid, bool);
  vtkGetMacro(ProjectionValid, bool);
  /// T_FG^Source of the latest shot (mm); meaningful only when FGToSourceValid.
  vtkGetObjectMacro(FGToSource, vtkMatrix4x4);
  vtkSetMacro(FGToSourceValid, bool);
  vtkGetMacro(FGToSourceValid, bool);
  /// T_MT^FG from the pyramid-phantom calibration (mm); meaningful only when TrackerToFGValid.
  vtkGetObjectMacro(TrackerToFG, vtkMatrix4x4);
  vtkSetMacro(TrackerToFGValid, bool);
  vtkGetMacro(TrackerToFGValid, bool);
  /// The tracker calibration's fiducial registration error (RMS, mm) and its point count.
  vtkSetMacro(TrackerCalibrationFREMm, double);
  vtkGetMacro(TrackerCalibrationFREMm, double);
  vtkSetMacro(TrackerCalibrationPointCount, int);
  vtkGetMacro(TrackerCalibrationPointCount, int);

  /// Copy into the owned matrices (and mark them valid); Modified() once.
  void SetProjectionMatrix(vtkMatrix4x4* P);
  void SetFGToSource(vtkMatrix4x4* T);
  void SetTrackerToFG(vtkMatrix4x4* T);

protected:
  vtkMRMLMTFNCalibrationNode();
  ~vtkMRMLMTFNCalibrationNode() override;
  vtkMRMLMTFNCalibrationNode(const vtkMRMLMTFNCalibrationNode&) = delete;
  void operator=(const vtkMRMLMTFNCalibrationNode&) = delete;

  int ImageSize[2] = {0, 0};
  double PixelSpacing[2] = {1, 1};
  double SID = 0;
  double PrincipalPoint[2] = {0, 0};
  bool PrincipalPointSet = false;
  vtkMatrix4x4* ProjectionMatrix = nullptr;
  bool ProjectionValid = false;
  vtkMatrix4x4* FGToSource = nullptr;
  bool FGToSourceValid = false;
  vtkMatrix4x4* TrackerToFG = nullptr;
  bool TrackerToFGValid = false;
  double TrackerCalibrationFREMm = 0;
  int TrackerCalibrationPointCount = 0;
};

#endif
