#pragma once
// The C-arm's intrinsics (pinhole model of the Source frame, Docs/Conventions.md): image
// size W x H px, pixel spacing (mm per px at the detector plane), SID (mm) and principal
// point (px, pixel centres at integer (u, v); by default the image centre ((W-1)/2, (H-1)/2)).
// K = [[SID/s_u, 0, c_u], [0, SID/s_v, c_v], [0, 0, 1]]. Shared by the DRR filter, the pose
// estimator, the registration and the metrics.
#include "vtkMTFNModule.h"
#include "vtkMTFNObject.h"

class vtkMatrix3x3;
class vtkMatrix4x4;

class VTKMTFN_EXPORT vtkMTFNCArmCamera : public vtkMTFNObject {
public:
  static vtkMTFNCArmCamera* New();
  vtkTypeMacro(vtkMTFNCArmCamera, vtkMTFNObject);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  /// Image size W x H (px). With the default principal point, it follows the size.
  void SetImageSize(int width, int height);
  vtkGetVector2Macro(ImageSize, int);
  /// mm per image pixel at the detector plane (u, v).
  vtkSetVector2Macro(PixelSpacing, double);
  vtkGetVector2Macro(PixelSpacing, double);
  /// Source-to-image distance (mm).
  vtkSetMacro(SID, double);
  vtkGetMacro(SID, double);
  /// Principal point (px). Setting it fixes it; UseImageCentre() returns to the default.
  void SetPrincipalPoint(double u, double v);
  vtkGetVector2Macro(PrincipalPoint, double);
  void UseImageCentre();
  vtkGetMacro(PrincipalPointSet, bool);

  /// Read the intrinsics from a carm.json (the project's C-arm file). Returns false on a
  /// missing or malformed file (the message names the field).
  bool ReadJSON(const char* path);

  /// K (px). False when the intrinsics are invalid (non-positive size, SID or spacing).
  bool GetIntrinsicMatrix(vtkMatrix3x3* K);
  /// P = K [I|0] T_X^Source into rows 0-2 of `P` (row 3 is (0, 0, 0, 1), not part of P).
  bool GetProjectionMatrix(vtkMatrix4x4* XToSource, vtkMatrix4x4* P);
  /// Pixel (u, v) of point p of frame X (mm). False for a point at or behind the focal spot.
  bool ProjectPoint(vtkMatrix4x4* XToSource, const double p[3], double uv[2]);
  /// The camera of down-sampling level k into `out`: size floor(W/k) x floor(H/k), spacing
  /// k s, principal point (c + 0.5)/k - 0.5.
  bool GetCameraAtLevel(int k, vtkMTFNCArmCamera* out);

  void DeepCopy(vtkMTFNCArmCamera* other);

protected:
  vtkMTFNCArmCamera() = default;
  ~vtkMTFNCArmCamera() override = default;

  int ImageSize[2] = {0, 0};
  double PixelSpacing[2] = {1, 1};
  double SID = 0;
  double PrincipalPoint[2] = {-0.5, -0.5};
  bool PrincipalPointSet = false;

private:
  vtkMTFNCArmCamera(const vtkMTFNCArmCamera&) = delete;
  void operator=(const vtkMTFNCArmCamera&) = delete;
};
