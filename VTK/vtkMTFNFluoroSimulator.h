#pragma once
// Simulated fluoroscopy of a CT and the mounting frame, as the evaluation cases are made
// (the engine's simulator: exact Siddon projection, an air term, the frame's analytic line
// integrals, focal-spot blur and Poisson noise; deliberately not the registration's model).
// Poses come as T_Patient^Source and T_FG^Source, or from C-arm angles (SetPosesFromAngles).
#include "vtkMTFNModule.h"
#include "vtkMTFNObject.h"

#include <memory>

class vtkImageData;
class vtkMatrix4x4;
class vtkMTFNCArmCamera;
class vtkMTFNFrameDefinition;

class VTKMTFN_EXPORT vtkMTFNFluoroSimulator : public vtkMTFNObject {
public:
  static vtkMTFNFluoroSimulator* New();
  vtkTypeMacro(vtkMTFNFluoroSimulator, vtkMTFNObject);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  /// The patient CT in HU (geometry as for vtkMTFNDRRFilter).
  virtual void SetCTImage(vtkImageData* ct);
  vtkGetObjectMacro(CTImage, vtkImageData);
  virtual void SetIJKToLPSMatrix(vtkMatrix4x4* matrix);
  vtkGetObjectMacro(IJKToLPSMatrix, vtkMatrix4x4);
  virtual void SetCamera(vtkMTFNCArmCamera* camera);
  vtkGetObjectMacro(Camera, vtkMTFNCArmCamera);
  /// The frame whose fiducials and plates are drawn (none: no frame in the image).
  virtual void SetFrame(vtkMTFNFrameDefinition* frame);
  vtkGetObjectMacro(Frame, vtkMTFNFrameDefinition);
  /// T_Patient^Source and T_FG^Source (owned; set by value with DeepCopy or SetPosesFromAngles).
  vtkGetObjectMacro(PatientToSource, vtkMatrix4x4);
  vtkGetObjectMacro(FGToSource, vtkMatrix4x4);

  /// The poses of a simulated case: primary (LAO > 0) and secondary (CRA > 0) angles in
  /// degrees, source-isocentre distance (mm), the isocentre at the CT's centre, the frame
  /// fgDepth mm posterior of it (Docs/Conventions.md). Needs the CT.
  bool SetPosesFromAngles(double primaryDeg, double secondaryDeg, double sodMm, double fgDepthMm);

  vtkSetMacro(Photons, double); ///< counts per pixel without attenuation (default 2000)
  vtkGetMacro(Photons, double);
  vtkSetMacro(FocalSpotMm, double); ///< focal-spot FWHM (default 0.6 mm)
  vtkGetMacro(FocalSpotMm, double);
  vtkSetMacro(Noise, bool); ///< Poisson noise (default on)
  vtkGetMacro(Noise, bool);
  vtkBooleanMacro(Noise, bool);
  vtkSetMacro(Seed, int);
  vtkGetMacro(Seed, int);
  vtkSetMacro(NumberOfThreads, int);
  vtkGetMacro(NumberOfThreads, int);

  bool Simulate();
  /// The last image: line integral (noisy, what a detector reports), photon counts (the
  /// display image, attenuating dark) and the noise-free line integral; W x H x 1 float.
  void GetLineIntegral(vtkImageData* out);
  void GetCounts(vtkImageData* out);
  void GetNoiseFree(vtkImageData* out);

protected:
  vtkMTFNFluoroSimulator();
  ~vtkMTFNFluoroSimulator() override;

  vtkImageData* CTImage = nullptr;
  vtkMatrix4x4* IJKToLPSMatrix = nullptr;
  vtkMTFNCArmCamera* Camera = nullptr;
  vtkMTFNFrameDefinition* Frame = nullptr;
  vtkMatrix4x4* PatientToSource = nullptr;
  vtkMatrix4x4* FGToSource = nullptr;
  double Photons = 2000;
  double FocalSpotMm = 0.6;
  bool Noise = true;
  int Seed = 1;
  int NumberOfThreads = 0;

private:
  vtkMTFNFluoroSimulator(const vtkMTFNFluoroSimulator&) = delete;
  void operator=(const vtkMTFNFluoroSimulator&) = delete;
  struct Internals;
  std::unique_ptr<Internals> Internal;
};
