#pragma once
// Digitally reconstructed radiograph of a CT: a vtkImageAlgorithm over the engine's ray
// caster (or its exact Siddon tracer).
//
// Input: a CT in HU (vtkImageData, any scalar type, component 0) in Patient space (LPS, mm).
// Its geometry is VTK 9.1's oriented image: voxel centre of index (i, j, k) at
// Origin + DirectionMatrix * diag(Spacing) * (i, j, k), as ITK and the engine define it.
// Many VTK filters and readers ignore or drop the direction matrix; where the geometry is
// held beside the image (Slicer: unit image, IJK-to-RAS on the volume node), set
// IJKToLPSMatrix instead (Slicer: diag(-1, -1, 1, 1) * IJKToRAS) and the image's own
// origin, spacing and direction are not used.
//
// Parameters: the camera (vtkMTFNCArmCamera), the pose T_Patient^Source (PatientToSource),
// the pyramid level k, mu of water (mu = mu_water max(0, 1 + HU/1000)), the sampling.
//
// Output: W' x H' x 1 float image of line integrals of mu (dimensionless), W' x H' the
// camera's size at level k; pixel (u, v) is image index (i, j) = (u, v), row 0 first as the
// engine stores it (VTK draws j upwards: flip for display, not for data); spacing the
// level's pixel spacing (mm at the detector), origin 0.
//
// The attenuation volume is kept between updates: a new pose, camera or level re-casts only.
#include "vtkMTFNModule.h"

#include <vtkImageAlgorithm.h>

#include <memory>
#include <string>

class vtkMatrix4x4;
class vtkMTFNCArmCamera;

class VTKMTFN_EXPORT vtkMTFNDRRFilter : public vtkImageAlgorithm {
public:
  static vtkMTFNDRRFilter* New();
  vtkTypeMacro(vtkMTFNDRRFilter, vtkImageAlgorithm);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  /// The C-arm's intrinsics at full resolution.
  virtual void SetCamera(vtkMTFNCArmCamera* camera);
  vtkGetObjectMacro(Camera, vtkMTFNCArmCamera);
  /// T_Patient^Source, rigid (mm).
  virtual void SetPatientToSource(vtkMatrix4x4* matrix);
  vtkGetObjectMacro(PatientToSource, vtkMatrix4x4);
  /// Optional: voxel index to LPS (mm), replacing the input image's own geometry.
  virtual void SetIJKToLPSMatrix(vtkMatrix4x4* matrix);
  vtkGetObjectMacro(IJKToLPSMatrix, vtkMatrix4x4);

  /// Pyramid level k >= 1: k x k detector pixels per DRR pixel (default 1).
  vtkSetMacro(Level, int);
  vtkGetMacro(Level, int);
  /// mu of water, 1/mm (default 0.0194, about 70 keV).
  vtkSetMacro(MuWater, double);
  vtkGetMacro(MuWater, double);
  /// Uniform sampling's step along the ray, mm; 0 (default): the smallest voxel spacing.
  vtkSetMacro(StepMm, double);
  vtkGetMacro(StepMm, double);
  /// 0: uniform trilinear samples (default); 1: one sample per voxel plane (Joseph).
  vtkSetClampMacro(Sampling, int, 0, 1);
  vtkGetMacro(Sampling, int);
  void SetSamplingToUniform() { this->SetSampling(0); }
  void SetSamplingToVoxelPlanes() { this->SetSampling(1); }
  /// Exact path lengths (Siddon-Jacobs) instead of ray marching; slow, for checks.
  vtkSetMacro(Exact, bool);
  vtkGetMacro(Exact, bool);
  vtkBooleanMacro(Exact, bool);
  /// Threads; 0 (default): all cores.
  vtkSetMacro(NumberOfThreads, int);
  vtkGetMacro(NumberOfThreads, int);

  /// The error API of every vtkMTFN class (see vtkMTFNObject.h): 0 none, 2 invalid input,
  /// 3 processing failed, 1 other. An update that fails leaves an empty output.
  int GetLastErrorKind() const { return this->LastErrorKind; }
  const char* GetLastErrorMessage() const { return this->LastErrorMessage.c_str(); }
  void ClearLastError();

  vtkMTimeType GetMTime() override;

protected:
  vtkMTFNDRRFilter();
  ~vtkMTFNDRRFilter() override;

  int FillInputPortInformation(int port, vtkInformation* info) override;
  int RequestInformation(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  int RequestUpdateExtent(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;

  void SetLastError(int kind, const std::string& message);

  vtkMTFNCArmCamera* Camera = nullptr;
  vtkMatrix4x4* PatientToSource = nullptr;
  vtkMatrix4x4* IJKToLPSMatrix = nullptr;
  int Level = 1;
  double MuWater;
  double StepMm = 0;
  int Sampling = 0;
  bool Exact = false;
  int NumberOfThreads = 0;
  int LastErrorKind = 0;
  std::string LastErrorMessage;

private:
  vtkMTFNDRRFilter(const vtkMTFNDRRFilter&) = delete;
  void operator=(const vtkMTFNDRRFilter&) = delete;
  struct Internals;
  std::unique_ptr<Internals> Internal;
};
