#pragma once
// The stages of the intensity-based registration (registerFluoroToCT composes them), each
// with its options, its result and an entry point of its own for tests and diagnostics:
//   stage 0  runTranslationSearchStage: the coarse cost on a grid of in-plane translations;
//            its cheapest, well separated points are the coarse stage's starts (off by default)
//   stage 1  runCoarseStage: CMA-ES at the coarse level from each start, the cheapest kept
//   stage 2  runFineStage: BOBYQA at the fine level from the coarse result
// Every stage works on a RegistrationLevel (the fixed image, metric, camera and volume of its
// level), optimises a 6-parameter correction in the Source-aligned frame about the CT centre
// recomputed at its start (PoseParameterization), reports progress with its own fraction
// (0 to 1; registerFluoroToCT maps it onto its part of the whole) and polls the cancellation
// token at least once per unit of work. A cancelled stage returns at once with `cancelled`
// set and no pose to use.
//
// The options hold no defaults of their own: the defaults live in FluoroCTRegistrationOptions,
// and the *StageOptions functions take each stage's share of them.
#include "Core/RunControl.h"
#include "Registration/FluoroCTRegistration.h"
#include "Registration/RegistrationLevel.h"

#include <string>
#include <string_view>
#include <vector>

namespace mtfn {

/// The stage names of ProgressUpdate::stage.
namespace stage_names {
constexpr std::string_view translationSearch = "translation search";
constexpr std::string_view coarse = "coarse";
constexpr std::string_view fine = "fine";
} // namespace stage_names

/// A pose T_Patient^Source with its cost at the stage's level.
struct StartPose {
  Mat4 patientToSource = Mat4::Identity();
  double cost = 0;
};

// ---- Stage 0: translation search ----

struct TranslationSearchOptions {
  Vec2 halfWidthMm = Vec2::Zero(); ///< grid half-widths along Source x, y at the CT centre, mm (>= 0)
  double stepMm = 0;               ///< grid step, mm (> 0)
  double minSeparationMm = 0;      ///< least distance between two chosen starts, mm
  int starts = 0;                  ///< how many starts to choose (>= 1)
  int threads = 0;                 ///< 0 = all cores
};
TranslationSearchOptions translationSearchOptions(const FluoroCTRegistrationOptions& options);
/// InputError for half-widths negative or not finite, a step <= 0, starts < 1, more than
/// 10000 grid points.
void checkTranslationSearchOptions(const TranslationSearchOptions& options);

struct TranslationSearchResult {
  /// The chosen grid points, cheapest first, each at least minSeparationMm from the others
  /// (greedy); empty when cancelled.
  std::vector<StartPose> starts;
  long evaluations = 0; ///< grid points evaluated
  bool cancelled = false;
};

/// The coarse cost at start translated by (i, j) x stepMm along Source x, y (about the CT
/// centre, no rotation), for |i| step <= halfWidth.x, |j| step <= halfWidth.y; progress per
/// batch of 16 grid points, the token checked before each batch.
TranslationSearchResult runTranslationSearchStage(const RegistrationLevel& coarse, const Vec3& centrePatient,
                                                  const Mat4& startPatientToSource,
                                                  const TranslationSearchOptions& options,
                                                  const RunControl& control = {});

// ---- Stage 1: CMA-ES at the coarse level ----

struct CoarseStageOptions {
  PoseParameterKind parameters = PoseParameterKind::Se3;
  Vec6 sigma = Vec6::Ones();   ///< initial standard deviations (rad x3, mm x3: Source x, y, depth z)
  double boxSigmas = 0;        ///< search box: +-boxSigmas of them
  int populationSize = 0;      ///< lambda (>= 2)
  long maxEvaluations = 0;     ///< per start
  double tolX = 0, tolFun = 0; ///< tolX in sigma units
  std::uint64_t seed = 1;      ///< start k (0-based) runs with seed + k
  int threads = 0;             ///< the lambda DRRs of a generation in parallel; 0 = all cores
};
CoarseStageOptions coarseStageOptions(const FluoroCTRegistrationOptions& options);

struct CoarseStageResult {
  /// The cheapest start's outcome: its CMA-ES mean, or its best sample, or the start itself,
  /// whichever costs least (ties: the later start). Meaningless when !found or cancelled.
  Mat4 patientToSource = Mat4::Identity();
  double cost = 0;
  bool found = false;   ///< some start gave a finite cost
  std::string stop;     ///< the kept start's CMA-ES stop reason ("start k of N: ..." with several)
  long evaluations = 0; ///< CMA-ES evaluations, plus one per start for its mean
  bool cancelled = false;
};

/// One CMA-ES per start (in order), the token checked before each and after every generation.
CoarseStageResult runCoarseStage(const RegistrationLevel& coarse, const Vec3& centrePatient,
                                 const std::vector<StartPose>& starts, const CoarseStageOptions& options,
                                 const RunControl& control = {});

// ---- Stage 2: BOBYQA at the fine level ----

struct FineStageOptions {
  PoseParameterKind parameters = PoseParameterKind::Se3;
  Vec6 halfWidth = Vec6::Ones(); ///< box half-widths about the start (rad x3, mm x3); initial step a quarter
  long maxEvaluations = 0;
  double xtolRel = 0; ///< final trust radius relative to the initial step
  int threads = 0;    ///< each DRR and similarity multi-threaded; 0 = all cores
};
FineStageOptions fineStageOptions(const FluoroCTRegistrationOptions& options);

struct FineStageResult {
  Mat4 patientToSource = Mat4::Identity(); ///< the best pose BOBYQA saw; meaningless when cancelled
  double cost = 0;
  double startCost = 0; ///< the cost at the start pose (BOBYQA's first evaluation; oracle 12.c)
  long evaluations = 0;
  std::string stop; ///< NLopt's result name, e.g. "XTOL_REACHED"
  bool cancelled = false;
};

/// BOBYQA from `start`, the token checked before it and after every evaluation.
FineStageResult runFineStage(const RegistrationLevel& fine, const Vec3& centrePatient, const Mat4& startPatientToSource,
                             const FineStageOptions& options, const RunControl& control = {});

} // namespace mtfn
