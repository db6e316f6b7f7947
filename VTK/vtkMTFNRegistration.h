#pragma once
// Intensity-based 2D/3D registration of one fluoro image to a CT (the engine's two-level
// registration: CMA-ES at the coarse level, BOBYQA at the fine level, PGNCC similarity;
// Docs/Registration.md), from an initial T_Patient^Source (the C-arm pose and init.json's
// patient pose, or the naive nominal pose).
//
// Inputs: the fixed image in the line-integral domain at full resolution (the camera's size),
// the CT in HU (geometry as for vtkMTFNDRRFilter: the image's own oriented geometry, or
// IJKToLPSMatrix), the camera, the initial pose. The per-level attenuation volumes are
// prepared on the first Run() and kept while the CT, the camera, the levels and the SOD
// stay the same.
//
// Progress: Run() fires vtkCommand::ProgressEvent (call data: a double* to the fraction of the
// whole call in [0, 1], never decreasing) between units of work, on the thread that called
// Run(); GetProgress(), GetProgressStage(), GetProgressEvaluations() and GetProgressBestCost()
// describe the latest report. Cancel() (from such an observer, or another thread) stops the
// run at the next unit of work: Run() returns false with GetCancelled() true and no error.
#include "vtkMTFNModule.h"
#include "vtkMTFNObject.h"

#include <memory>
#include <string>

class vtkImageData;
class vtkMatrix4x4;
class vtkMTFNCArmCamera;

class VTKMTFN_EXPORT vtkMTFNRegistration : public vtkMTFNObject {
public:
  static vtkMTFNRegistration* New();
  vtkTypeMacro(vtkMTFNRegistration, vtkMTFNObject);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  virtual void SetFixedImage(vtkImageData* image);
  vtkGetObjectMacro(FixedImage, vtkImageData);
  virtual void SetCTImage(vtkImageData* ct);
  vtkGetObjectMacro(CTImage, vtkImageData);
  virtual void SetIJKToLPSMatrix(vtkMatrix4x4* matrix);
  vtkGetObjectMacro(IJKToLPSMatrix, vtkMatrix4x4);
  virtual void SetCamera(vtkMTFNCArmCamera* camera);
  vtkGetObjectMacro(Camera, vtkMTFNCArmCamera);
  /// T_Patient^Source to start from (rigid, mm).
  virtual void SetInitialPatientToSource(vtkMatrix4x4* matrix);
  vtkGetObjectMacro(InitialPatientToSource, vtkMatrix4x4);

  /// Source-isocentre distance used to size the level volumes (mm); 0 (default): 0.6 SID.
  vtkSetMacro(SOD, double);
  vtkGetMacro(SOD, double);
  /// Pyramid levels of the stages (defaults 8 and 4).
  vtkSetMacro(CoarseLevel, int);
  vtkGetMacro(CoarseLevel, int);
  vtkSetMacro(FineLevel, int);
  vtkGetMacro(FineLevel, int);
  /// Run the coarse (CMA-ES) and the fine (BOBYQA) stage (both by default).
  vtkSetMacro(RunCoarse, bool);
  vtkGetMacro(RunCoarse, bool);
  vtkBooleanMacro(RunCoarse, bool);
  vtkSetMacro(RunFine, bool);
  vtkGetMacro(RunFine, bool);
  vtkBooleanMacro(RunFine, bool);
  /// Evaluation budgets of the stages (defaults: the engine's, 1600 and 400).
  vtkSetMacro(CoarseMaxEvaluations, int);
  vtkGetMacro(CoarseMaxEvaluations, int);
  vtkSetMacro(FineMaxEvaluations, int);
  vtkGetMacro(FineMaxEvaluations, int);
  /// CMA-ES seed (default 1): the same seed gives the same result.
  vtkSetMacro(Seed, int);
  vtkGetMacro(Seed, int);
  /// Threads; 0 (default): all cores.
  vtkSetMacro(NumberOfThreads, int);
  vtkGetMacro(NumberOfThreads, int);

  /// Register (the method is not called Register: that is vtkObjectBase's reference
  /// counting). False on bad input (a fixed image of the wrong size, a non-rigid pose, a CT
  /// out of view, bad options).
  bool Run();

  /// Stop the running Run() at its next unit of work (a CMA-ES generation, a BOBYQA
  /// evaluation). Safe from a progress observer and from another thread.
  void Cancel();
  /// Whether the last Run() was cancelled (it then has no result).
  vtkGetMacro(Cancelled, bool);
  /// The latest progress report of Run(): the fraction of the whole call, the stage
  /// ("translation search", "coarse", "fine"), its evaluations so far and its best cost (NaN
  /// while it has none).
  vtkGetMacro(Progress, double);
  const char* GetProgressStage() { return this->ProgressStage.c_str(); }
  vtkGetMacro(ProgressEvaluations, int);
  vtkGetMacro(ProgressBestCost, double);

  /// Results of the last successful Run().
  vtkGetObjectMacro(PatientToSource, vtkMatrix4x4); ///< the registered T_Patient^Source
  vtkGetMacro(InitialCost, double);                 ///< PGNCC cost of the initial pose at the coarse level
  vtkGetMacro(CoarseCost, double);                  ///< after the coarse stage
  vtkGetMacro(Cost, double);                        ///< final (fine level when the fine stage ran); lower is better
  vtkGetMacro(CoarseEvaluations, int);
  vtkGetMacro(FineEvaluations, int);
  int GetEvaluations() { return this->CoarseEvaluations + this->FineEvaluations; }
  vtkGetMacro(TotalSeconds, double);
  /// Why each stage stopped (the optimisers' words).
  const char* GetCoarseStop() { return this->CoarseStop.c_str(); }
  const char* GetFineStop() { return this->FineStop.c_str(); }

  /// The cost a stage (0 coarse, 1 fine) gives a pose, nothing optimised (diagnostics: the
  /// truth against the result). NaN on invalid input.
  double CostAt(vtkMatrix4x4* patientToSource, int stage);

protected:
  vtkMTFNRegistration();
  ~vtkMTFNRegistration() override;

  vtkImageData* FixedImage = nullptr;
  vtkImageData* CTImage = nullptr;
  vtkMatrix4x4* IJKToLPSMatrix = nullptr;
  vtkMTFNCArmCamera* Camera = nullptr;
  vtkMatrix4x4* InitialPatientToSource = nullptr;
  double SOD = 0;
  int CoarseLevel = 8, FineLevel = 4;
  bool RunCoarse = true, RunFine = true;
  int CoarseMaxEvaluations = 1600, FineMaxEvaluations = 400;
  int Seed = 1;
  int NumberOfThreads = 0;
  vtkMatrix4x4* PatientToSource = nullptr;
  double InitialCost = 0, CoarseCost = 0, Cost = 0, TotalSeconds = 0;
  int CoarseEvaluations = 0, FineEvaluations = 0;
  std::string CoarseStop, FineStop;
  bool Cancelled = false;
  double Progress = 0;
  std::string ProgressStage;
  int ProgressEvaluations = 0;
  double ProgressBestCost = 0;

private:
  vtkMTFNRegistration(const vtkMTFNRegistration&) = delete;
  void operator=(const vtkMTFNRegistration&) = delete;
  struct Internals;
  std::unique_ptr<Internals> Internal;
};
