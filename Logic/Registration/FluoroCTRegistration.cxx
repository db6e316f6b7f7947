#include "Registration/FluoroCTRegistration.h"

#include "Core/Error.h"
#include "Core/Parallel.h"
#include "Geometry/RigidTransform.h"
#include "Registration/RegistrationLevel.h"
#include "Registration/RegistrationStages.h"

#include <chrono>
#include <cmath>
#include <vector>

namespace mtfn {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

int threadCount(int requested) { return requested > 0 ? requested : defaultThreadCount(); }

/// The checks made before any work: InputError for what registerFluoroToCT refuses.
void checkInputs(const cv::Mat& fixedFull, const LevelVolumes& volumes, const Mat4& initial,
                 const FluoroCTRegistrationOptions& o) {
  const std::string why = rigidTransformProblem(initial, 1e-6);
  if (!why.empty()) throw InputError("registration: the initial pose is not rigid: " + why);
  const CArmCamera full = volumes.camera(1);
  if (fixedFull.cols != full.width() || fixedFull.rows != full.height())
    throw InputError("registration: the fixed image is " + std::to_string(fixedFull.cols) + "x" +
                     std::to_string(fixedFull.rows) + ", the camera " + std::to_string(full.width()) + "x" +
                     std::to_string(full.height()));
  if (o.populationSize < 2) throw InputError("registration: populationSize must be >= 2");
  if (!o.searchHalfWidthMm.allFinite() || (o.searchHalfWidthMm.array() < 0).any())
    throw InputError("registration: searchHalfWidthMm must be finite and >= 0 (mm)");
  if ((o.searchHalfWidthMm.array() > 0).any()) checkTranslationSearchOptions(translationSearchOptions(o));
  if (!(o.basinCheckMm >= 0)) throw InputError("registration: basinCheckMm must be >= 0 (mm; 0 = off)");
}

/// The initial pose's coarse cost; InputError when its DRR is zero everywhere.
double initialCost(const RegistrationLevel& coarse, const Mat4& initial, int threads) {
  cv::Mat drr;
  const double c = coarse.cost(initial, drr, threads);
  double maxv = 0;
  cv::minMaxLoc(drr, nullptr, &maxv);
  if (!(maxv > 0))
    throw InputError(
        "registration: the CT does not overlap the view at the initial pose (the DRR is zero "
        "everywhere); check the CT and the initial pose");
  return c;
}

/// How the whole call's progress fraction is shared: by each stage's measured share of the
/// time (bench register: a start's CMA-ES ~450 coarse evaluations, the fine stage ~50
/// evaluations of ~5 coarse ones each), in units of coarse evaluations.
struct ProgressShares {
  double search = 0, coarse = 0, fine = 0;
  ProgressShares(const FluoroCTRegistrationOptions& o, bool search) {
    if (o.runCoarse && search) {
      const TranslationSearchOptions s = translationSearchOptions(o);
      this->search =
          (2 * std::floor(s.halfWidthMm.x() / s.stepMm) + 1) * (2 * std::floor(s.halfWidthMm.y() / s.stepMm) + 1);
    }
    if (o.runCoarse) coarse = 450.0 * (search ? o.searchStarts : 1);
    if (o.runFine) fine = 250;
    const double total = this->search + coarse + fine;
    if (total > 0) this->search /= total, coarse /= total, fine /= total;
  }
};

FluoroCTRegistrationResult cancelled(FluoroCTRegistrationResult res, const Mat4& initial, Clock::time_point t0) {
  res.cancelled = true;
  res.patientToSource = res.coarsePatientToSource = initial; // no result to use
  res.totalSeconds = since(t0);
  return res;
}

} // namespace

double registrationCostAt(const cv::Mat& fixedFull, const LevelVolumes& volumes, const Mat4& pose,
                          RegistrationStage stage, const FluoroCTRegistrationOptions& o) {
  const std::string why = rigidTransformProblem(pose, 1e-6);
  if (!why.empty()) throw InputError("registration: the pose is not rigid: " + why);
  const int threads = threadCount(o.threads);
  const bool fine = stage == RegistrationStage::Fine;
  const RegistrationLevel L(fixedFull, volumes, fine ? o.fineLevel : o.coarseLevel,
                            fine ? o.fineRadius : o.coarseRadius, fine ? o.fineWeighting : o.coarseWeighting, o.mask,
                            threads);
  cv::Mat drr;
  return L.cost(pose, drr, threads);
}

FluoroCTRegistrationResult registerFluoroToCT(const cv::Mat& fixedFull, const LevelVolumes& volumes,
                                              const Vec3& centrePatient, const Mat4& initial,
                                              const FluoroCTRegistrationOptions& o, const RunControl& control) {
  const auto t0 = Clock::now();
  checkInputs(fixedFull, volumes, initial, o);
  const bool search = (o.searchHalfWidthMm.array() > 0).any();
  const int threads = threadCount(o.threads);
  const ProgressShares share(o, search);

  FluoroCTRegistrationResult res;
  res.patientToSource = initial;
  res.mask = o.mask;
  if (control.cancelled()) return cancelled(res, initial, t0);

  // Stages 0 and 1 on the coarse level (one similarity thread: the DRRs of a generation run
  // in parallel).
  {
    const auto t1 = Clock::now();
    const RegistrationLevel coarse(fixedFull, volumes, o.coarseLevel, o.coarseRadius, o.coarseWeighting, o.mask, 1);
    res.initialCost = initialCost(coarse, initial, threads);
    res.coarseCost = res.initialCost;
    // Where CMA-ES starts: the initial pose, or stage 0's best local minima (with their costs).
    std::vector<StartPose> starts{{initial, res.initialCost}};
    if (o.runCoarse && search) {
      const TranslationSearchResult s = runTranslationSearchStage(
          coarse, centrePatient, initial, translationSearchOptions(o), control.part(0, share.search));
      res.searchEvaluations = res.coarseEvaluations = s.evaluations;
      if (s.cancelled) return cancelled(res, initial, t0);
      starts = s.starts;
    }
    if (o.runCoarse) {
      const CoarseStageResult c = runCoarseStage(coarse, centrePatient, starts, coarseStageOptions(o),
                                                 control.part(share.search, share.search + share.coarse));
      res.coarseEvaluations = res.searchEvaluations + c.evaluations;
      if (c.cancelled) return cancelled(res, initial, t0);
      res.coarseStop = "no start improved on the initial pose";
      if (c.found && c.cost <= res.coarseCost) { // never worse than the initial pose
        res.patientToSource = c.patientToSource;
        res.coarseCost = c.cost;
        res.coarseStop = c.stop;
      }
    }
    if (o.runCoarse && !search && o.basinCheckMm > 0) {
      // The basin check: the start mirrored about itself, away from where CMA-ES went.
      const PoseParameterization about(initial, centrePatient, PoseParameterKind::RotationVector);
      const Vec3 moved = transformPoint(res.patientToSource, centrePatient) - transformPoint(initial, centrePatient);
      if (moved.head<2>().norm() > o.basinCheckMm) {
        Vec6 d = Vec6::Zero();
        d.segment<2>(3) = -moved.head<2>();
        const Mat4 other = about.patientToSource(d);
        cv::Mat drr;
        CoarseStageOptions co = coarseStageOptions(o);
        co.seed = o.seed + 1;
        const double at = share.search + share.coarse;
        const CoarseStageResult m = runCoarseStage(coarse, centrePatient, {{other, coarse.cost(other, drr, threads)}},
                                                   co, control.part(at, at));
        res.coarseEvaluations += m.evaluations + 1;
        if (m.cancelled) return cancelled(res, initial, t0);
        res.basinChecked = true;
        if (m.found && m.cost < res.coarseCost) {
          res.basinSwitched = true;
          res.patientToSource = m.patientToSource;
          res.coarseCost = m.cost;
          res.coarseStop = "basin check: " + m.stop;
        }
      }
    }
    res.coarseSeconds = since(t1);
  }
  res.cost = res.coarseCost;
  res.coarsePatientToSource = res.patientToSource;

  // Stage 2: BOBYQA at the fine level, the frame recomputed at the coarse result.
  if (o.runFine) {
    const auto t2 = Clock::now();
    const RegistrationLevel fine(fixedFull, volumes, o.fineLevel, o.fineRadius, o.fineWeighting, o.mask, threads,
                                 o.fineCastPair);
    const FineStageResult f = runFineStage(fine, centrePatient, res.patientToSource, fineStageOptions(o),
                                           control.part(share.search + share.coarse, 1));
    res.fineEvaluations = f.evaluations;
    if (f.cancelled) return cancelled(res, initial, t0);
    res.fineStartCost = f.startCost;
    res.patientToSource = f.patientToSource;
    res.cost = f.cost;
    res.fineStop = f.stop;
    res.fineSeconds = since(t2);
  }
  res.totalSeconds = since(t0);
  return res;
}

} // namespace mtfn
