#pragma once
// A stored fluoro image (a monitor grab or a Plus Image_Reference frame, attenuating dark or
// bright) as the engine's line-integral image, by the engine's one conversion: flip as the
// C-arm stores it, then -ln(I / I0) with I clamped to [floor, I0] (Docs/Conventions.md).
#include "vtkMTFNModule.h"
#include "vtkMTFNObject.h"

class vtkImageData;

class VTKMTFN_EXPORT vtkMTFNFluoroImage : public vtkMTFNObject {
public:
  static vtkMTFNFluoroImage* New();
  vtkTypeMacro(vtkMTFNFluoroImage, vtkMTFNObject);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  enum Polarity { AttenuatingDark = 0, AttenuatingBright = 1 };
  /// Attenuating objects dark (default: the stored value is the transmitted intensity I) or
  /// bright (stored I0 - I).
  vtkSetClampMacro(Polarity, int, 0, 1);
  vtkGetMacro(Polarity, int);
  /// I0, the unattenuated intensity; 0 (default): the image's maximum.
  vtkSetMacro(I0, double);
  vtkGetMacro(I0, double);
  enum Flip { FlipNone = 0, FlipU, FlipV, FlipRot180 };
  /// How the image is stored relative to the camera (carm.json's "flip"; default none).
  vtkSetClampMacro(Flip, int, 0, 3);
  vtkGetMacro(Flip, int);

  /// The line-integral image of `stored` (2D, one component, any scalar type) into `out`.
  bool ToLineIntegral(vtkImageData* stored, vtkImageData* out);

protected:
  vtkMTFNFluoroImage() = default;
  ~vtkMTFNFluoroImage() override = default;

  int Polarity = AttenuatingDark;
  double I0 = 0;
  int Flip = FlipNone;

private:
  vtkMTFNFluoroImage(const vtkMTFNFluoroImage&) = delete;
  void operator=(const vtkMTFNFluoroImage&) = delete;
};
