#include "vtkMTFNRegistration.h"

#include "vtkMTFNCArmCamera.h"
#include "vtkMTFNConvert.h"
#include "vtkMTFNErrorGuard.h"

#include "Core/RunControl.h"
#include "Registration/CaseRegistration.h"
#include "Registration/FluoroCTRegistration.h"

#include <vtkCommand.h>
#include <vtkImageData.h>
#include <vtkMatrix4x4.h>
#include <vtkObjectFactory.h>

#include <limits>
#include <optional>

vtkStandardNewMacro(vtkMTFNRegistration);
vtkCxxSetObjectMacro(vtkMTFNRegistration, FixedImage, vtkImageData);
vtkCxxSetObjectMacro(vtkMTFNRegistration, CTImage, vtkImageData);
vtkCxxSetObjectMacro(vtkMTFNRegistration, IJKToLPSMatrix, vtkMatrix4x4);
vtkCxxSetObjectMacro(vtkMTFNRegistration, Camera, vtkMTFNCArmCamera);
vtkCxxSetObjectMacro(vtkMTFNRegistration, InitialPatientToSource, vtkMatrix4x4);

// The level volumes of the last CT and what they were made from: preparing them takes
// longer than a registration's DRRs at the coarse level.
struct vtkMTFNRegistration::Internals {
  std::optional<mtfn::LevelVolumes> volumes;
  mtfn::Vec3 centre = mtfn::Vec3::Zero();
  vtkImageData* image = nullptr;
  vtkMTimeType imageTime = 0, ijkTime = 0, cameraTime = 0;
  bool ijkSet = false;
  double sod = 0;
  int coarseLevel = 0, fineLevel = 0;
  mtfn::CancellationToken token; ///< the running Run()'s

  /// The volumes for r's CT, camera, SOD and levels, prepared when any changed.
  const mtfn::LevelVolumes& prepare(vtkMTFNRegistration& r);
};

vtkMTFNRegistration::vtkMTFNRegistration() : PatientToSource(vtkMatrix4x4::New()), Internal(new Internals) {
  const mtfn::FluoroCTRegistrationOptions defaults;
  this->CoarseLevel = defaults.coarseLevel;
  this->FineLevel = defaults.fineLevel;
  this->CoarseMaxEvaluations = static_cast<int>(defaults.coarseMaxEvaluations);
  this->FineMaxEvaluations = static_cast<int>(defaults.fineMaxEvaluations);
  this->Seed = static_cast<int>(defaults.seed);
}

vtkMTFNRegistration::~vtkMTFNRegistration() {
  this->SetFixedImage(nullptr);
  this->SetCTImage(nullptr);
  this->SetIJKToLPSMatrix(nullptr);
  this->SetCamera(nullptr);
  this->SetInitialPatientToSource(nullptr);
  this->PatientToSource->Delete();
}

void vtkMTFNRegistration::PrintSelf(ostream& os, vtkIndent indent) {
  this->Superclass::PrintSelf(os, indent);
  os << indent << "Levels: " << this->CoarseLevel << ", " << this->FineLevel << "\n";
  os << indent << "Cost: " << this->Cost << " (initial " << this->InitialCost << ")\n";
  os << indent << "Evaluations: " << this->CoarseEvaluations << " + " << this->FineEvaluations << "\n";
}

namespace {

// What the engine's registration options hold of this object's settings.
mtfn::FluoroCTRegistrationOptions optionsOf(vtkMTFNRegistration* r) {
  mtfn::FluoroCTRegistrationOptions o;
  o.coarseLevel = r->GetCoarseLevel();
  o.fineLevel = r->GetFineLevel();
  o.runCoarse = r->GetRunCoarse();
  o.runFine = r->GetRunFine();
  o.coarseMaxEvaluations = r->GetCoarseMaxEvaluations();
  o.fineMaxEvaluations = r->GetFineMaxEvaluations();
  o.seed = static_cast<std::uint64_t>(r->GetSeed());
  o.threads = r->GetNumberOfThreads();
  return o;
}

} // namespace

const mtfn::LevelVolumes& vtkMTFNRegistration::Internals::prepare(vtkMTFNRegistration& r) {
  const mtfn::CArmCamera cam = mtfnvtk::toCamera(r.Camera, "vtkMTFNRegistration: Camera");
  if (!r.CTImage) throw mtfn::InputError("vtkMTFNRegistration: no CTImage given");
  const vtkMTimeType ijk = r.IJKToLPSMatrix ? r.IJKToLPSMatrix->GetMTime() : 0;
  if (volumes && image == r.CTImage && imageTime == r.CTImage->GetMTime() && ijkSet == (r.IJKToLPSMatrix != nullptr) &&
      ijkTime == ijk && cameraTime == r.Camera->GetMTime() && sod == r.SOD && coarseLevel == r.CoarseLevel &&
      fineLevel == r.FineLevel)
    return *volumes;
  volumes.reset();
  const mtfn::VolumeF hu = mtfnvtk::toVolume(r.CTImage, r.IJKToLPSMatrix, "vtkMTFNRegistration: CTImage");
  mtfn::CArmSpec spec;
  spec.width = cam.width();
  spec.height = cam.height();
  spec.pixelSpacing = cam.pixelSpacing();
  spec.sid = cam.sid();
  spec.principalPoint = cam.principalPoint();
  if (r.SOD != 0) {
    if (!(r.SOD > 0) || r.SOD >= cam.sid())
      throw mtfn::InputError("vtkMTFNRegistration: SOD must be in (0, SID) mm (got " + std::to_string(r.SOD) + ")");
    spec.sod = r.SOD;
  }
  volumes.emplace(mtfn::prepareLevelVolumes(hu, spec, optionsOf(&r), r.NumberOfThreads));
  centre = hu.center();
  image = r.CTImage;
  imageTime = r.CTImage->GetMTime();
  ijkSet = r.IJKToLPSMatrix != nullptr;
  ijkTime = ijk;
  cameraTime = r.Camera->GetMTime();
  sod = r.SOD;
  coarseLevel = r.CoarseLevel;
  fineLevel = r.FineLevel;
  return *volumes;
}

bool vtkMTFNRegistration::Run() {
  this->ClearLastError();
  this->Cancelled = false;
  this->Progress = 0;
  this->ProgressStage.clear();
  this->ProgressEvaluations = 0;
  this->ProgressBestCost = std::numeric_limits<double>::quiet_NaN();
  bool cancelled = false;
  const bool ok = mtfnvtk::guard(MTFN_RECORDER, [&] {
    const mtfn::LevelVolumes& volumes = this->Internal->prepare(*this);
    const cv::Mat fixed = mtfnvtk::toImage(this->FixedImage, "vtkMTFNRegistration: FixedImage");
    const mtfn::Mat4 initial =
        mtfnvtk::toMat4(this->InitialPatientToSource, "vtkMTFNRegistration: InitialPatientToSource");
    mtfn::RunControl control;
    this->Internal->token = control.cancel;
    // The engine reports on this thread, between units of work: observers may update a
    // progress bar, process GUI events and call Cancel().
    control.progress = [this](const mtfn::ProgressUpdate& u) {
      this->Progress = u.fraction;
      this->ProgressStage.assign(u.stage.data(), u.stage.size());
      this->ProgressEvaluations = static_cast<int>(u.evaluations);
      this->ProgressBestCost = u.bestCost;
      double fraction = u.fraction;
      this->InvokeEvent(vtkCommand::ProgressEvent, &fraction);
    };
    const mtfn::FluoroCTRegistrationResult r =
        mtfn::registerFluoroToCT(fixed, volumes, this->Internal->centre, initial, optionsOf(this), control);
    if (r.cancelled) {
      cancelled = true;
      return;
    }
    mtfnvtk::fromMat4(r.patientToSource, this->PatientToSource);
    this->InitialCost = r.initialCost;
    this->CoarseCost = r.coarseCost;
    this->Cost = r.cost;
    this->CoarseEvaluations = static_cast<int>(r.coarseEvaluations);
    this->FineEvaluations = static_cast<int>(r.fineEvaluations);
    this->TotalSeconds = r.totalSeconds;
    this->CoarseStop = r.coarseStop;
    this->FineStop = r.fineStop;
    this->Modified();
  });
  this->Cancelled = cancelled;
  return ok && !cancelled;
}

void vtkMTFNRegistration::Cancel() { this->Internal->token.cancel(); }

double vtkMTFNRegistration::CostAt(vtkMatrix4x4* patientToSource, int stage) {
  this->ClearLastError();
  double cost = std::numeric_limits<double>::quiet_NaN();
  mtfnvtk::guard(MTFN_RECORDER, [&] {
    if (stage != 0 && stage != 1) throw mtfn::InputError("CostAt: stage must be 0 (coarse) or 1 (fine)");
    const mtfn::LevelVolumes& volumes = this->Internal->prepare(*this);
    cost = mtfn::registrationCostAt(mtfnvtk::toImage(this->FixedImage, "CostAt: FixedImage"), volumes,
                                    mtfnvtk::toMat4(patientToSource, "CostAt: patientToSource"),
                                    stage ? mtfn::RegistrationStage::Fine : mtfn::RegistrationStage::Coarse,
                                    optionsOf(this));
  });
  return cost;
}
