#pragma once
// Two-level intensity-based 2D/3D registration of one fluoroscopy image to a CT
// (Docs/Algorithms.md §12), after an optional translation grid search (stage 0): stage 1 = CMA-ES at level 8 with PGNCC r = 5, stage 2 = BOBYQA at
// level 4 with PGNCC r = 16 (xreg: 10), each optimising a 6-parameter correction in the Source-aligned
// frame about the CT centre, recomputed at the start of each stage (PoseParameterization,
// xreg's CamAlignRefFrameWithCurPose). DRRs from the fast ray caster through the
// per-level attenuation volumes (LevelVolumes); the lambda DRRs of a CMA-ES generation are
// rendered and scored in parallel (one thread per candidate, each DRR single-threaded:
// at 32 x 32 px a DRR is too small to split).
//
// Inputs are plain values: the fixed image at full resolution in the line-integral domain,
// the prepared level volumes (which carry the full-resolution camera), the CT centre and
// the initial T_Patient^Source.
#include "Core/RunControl.h"
#include "DRR/LevelVolumes.h"
#include "Geometry/ImageLevels.h" // fixedImageAtLevel, maskAtLevel (the level rule)
#include "Registration/PoseParameterization.h"
#include "Registration/RegistrationLevel.h" // TaskPair
#include "Similarity/ImageSimilarity.h"

#include <opencv2/core.hpp>

#include <cstdint>
#include <string>

namespace mtfn {

struct FluoroCTRegistrationOptions {
  int coarseLevel = 8, fineLevel = 4;
  /// PGNCC patch radii, pixels at the stage's level (xreg's pelvis app: 5 and 10). Fine 16:
  /// larger patches average more quantum noise, and the signal weights keep them on the
  /// structure (Docs/Registration.md, "Why the defaults").
  int coarseRadius = 5, fineRadius = 16;
  /// How each stage's PGNCC averages its patches (PatchGradNccOptions::PatchWeighting).
  /// MovingSignal, not xreg's Uniform: at 2000 photons uniform patches let quantum noise move
  /// the optimum; weighting them by the DRR's gradient spread keeps it (Docs/Registration.md,
  /// §1 item 6).
  using Weighting = PatchGradNccOptions::PatchWeighting;
  Weighting coarseWeighting = Weighting::MovingSignal, fineWeighting = Weighting::MovingSignal;
  PoseParameterKind parameters = PoseParameterKind::Se3;
  /// CMA-ES: initial standard deviations (rad x3, mm x3: Source x, y, depth z), sized from
  /// the expected initial error; the search box is +-boxSigmas of them.
  Vec6 coarseSigma = (Vec6() << 3 * M_PI / 180, 3 * M_PI / 180, 3 * M_PI / 180, 5, 5, 5).finished();
  double boxSigmas = 4;
  /// Stage 0, off by default: before CMA-ES, the coarse cost at a grid of in-plane
  /// translations of the patient (Source x, y at the CT centre, mm) within +-searchHalfWidthMm
  /// in steps of searchStepMm (at most 10000 points); a CMA-ES (each with coarseMaxEvaluations,
  /// seeds seed, seed + 1, ...) starts from each of the searchStarts cheapest grid points at
  /// least searchMinSeparationMm apart (half a vertebra: distinct basins) and the cheapest
  /// result goes on. For starts further off than PnP's error (patient movement since
  /// init.json): widening coarseSigma instead lets CMA-ES settle on a neighbouring vertebra.
  Vec2 searchHalfWidthMm = Vec2::Zero();
  double searchStepMm = 5, searchMinSeparationMm = 15;
  int searchStarts = 3;
  /// Stage 1's basin check (without stage 0, whose grid seeds every basin already): when the
  /// coarse result lies more than basinCheckMm from the start (the CT centre's in-plane
  /// displacement, Source x, y), the start sat between two basins of a periodic anatomy (the
  /// vertebrae ~30 mm apart) and CMA-ES may have taken the neighbour's. A second CMA-ES
  /// (seed + 1) starts from the start moved the other way by as much, and the cheaper result
  /// at the coarse level goes on. 0 = off. 15 mm: half a vertebra (Docs/Registration.md §5).
  double basinCheckMm = 15;
  /// CMA-ES lambda; even, so the two cores of a generation share it evenly. 14 rather than
  /// Hansen's 9 (n = 6): a larger population escapes the local optima the angle sweeps showed,
  /// for a few per cent more evaluations (Docs/Registration.md, "Why the defaults").
  int populationSize = 14;
  long coarseMaxEvaluations = 1600;
  /// CMA-ES stops when every coordinate's spread is below this many sigmas (tolX) or the
  /// generation's costs vary less than coarseTolFun. The coarse stage only has to bring the
  /// pose into the fine stage's reach: a level-8 pixel is 1.5 mm at the isocentre, so 0.15
  /// sigma saves evaluations at no cost beyond what the quantum noise moves the result anyway
  /// (Docs/Registration.md, "Why the defaults").
  double coarseTolX = 0.15, coarseTolFun = 1e-6;
  /// Level volumes (LevelVolumes::Options::ratio): coarse voxel side / pixel footprint per
  /// stage. Used by prepareLevelVolumes; registerFluoroToCT takes the volumes it is given.
  /// 1.5 and 2: 3-4x cheaper DRRs and a fraction of the full-resolution float CT's memory,
  /// at the same mPD (Docs/Registration.md, "Why the defaults").
  double coarseVolumeRatio = 1.5, fineVolumeRatio = 2;
  std::uint64_t seed = 1;
  /// BOBYQA: half-widths of the box about the coarse result (rad x3, mm x3); the initial
  /// step is a quarter of them.
  Vec6 fineHalfWidth = (Vec6() << 2 * M_PI / 180, 2 * M_PI / 180, 2 * M_PI / 180, 4, 4, 8).finished();
  long fineMaxEvaluations = 400;
  /// BOBYQA's final trust radius, relative to its initial step (0.02 x 1 mm = 0.02 mm): far
  /// below what the noise leaves, and about half the fine evaluations of 0.01 with the
  /// signal-weighted PGNCC (Docs/Registration.md, "Why the defaults").
  double fineXtolRel = 2e-2;
  bool runCoarse = true, runFine = true;
  /// Optional CV_8UC1 full-resolution mask (!= 0 = used), down-sampled per level.
  cv::Mat mask;
  int threads = 0; ///< 0 = all cores
  /// When set, the fine stage casts each DRR in two halves as its two tasks (the live
  /// navigation's warm re-registration on a persistent helper thread, Docs/Navigation.md),
  /// instead of with `threads`.
  TaskPair fineCastPair;
};

struct FluoroCTRegistrationResult {
  Mat4 patientToSource = Mat4::Identity();
  double initialCost = 0;                        ///< PGNCC of the initial pose at the coarse level
  double coarseCost = 0;                         ///< end of stage 1 (coarse level)
  double cost = 0;                               ///< final cost (fine level when stage 2 ran)
  Mat4 coarsePatientToSource = Mat4::Identity(); ///< the pose stage 1 handed to stage 2
  double fineStartCost = 0; ///< stage 2's cost at its start, i.e. at coarsePatientToSource (oracle 12.c)
  long coarseEvaluations = 0, fineEvaluations = 0; ///< coarse: stage 0 and 1 together
  long searchEvaluations = 0;                      ///< of coarseEvaluations, stage 0's grid
  /// Stage 1's basin check ran (the coarse result had moved more than basinCheckMm), and
  /// whether its result was the cheaper one and went on.
  bool basinChecked = false, basinSwitched = false;
  long evaluations() const { return coarseEvaluations + fineEvaluations; }
  double coarseSeconds = 0, fineSeconds = 0, totalSeconds = 0;
  std::string coarseStop, fineStop;
  cv::Mat mask; ///< the full-resolution mask used (options.mask), empty when none
  /// The call was cancelled (RunControl::cancel): no result; patientToSource is the initial
  /// pose, the costs and evaluations are those reached, nothing else holds.
  bool cancelled = false;
};

/// Throws InputError for a fixed image whose size does not fit the camera, levels not
/// prepared in `volumes`, a non-rigid initial pose, a CT that does not overlap the view
/// (the initial DRR is zero everywhere), or bad options (population < 2; stage 0's
/// half-widths negative or not finite, step <= 0, starts < 1, more than 10000 grid points).
/// The stages are those of Registration/RegistrationStages.h, run in order. `control`:
/// progress (stages "translation search", "coarse", "fine") and cancellation, polled at least
/// once per CMA-ES generation, BOBYQA evaluation and batch of grid points; a cancelled call
/// returns with `cancelled` set.
FluoroCTRegistrationResult registerFluoroToCT(const cv::Mat& fixedLineIntegral, const LevelVolumes& volumes,
                                              const Vec3& centrePatient, const Mat4& initialPatientToSource,
                                              const FluoroCTRegistrationOptions& options = {},
                                              const RunControl& control = {});

enum class RegistrationStage { Coarse, Fine };

/// The cost a stage (its level, patch radius and weighting from `options`, with the options'
/// mask) gives the pose T_Patient^Source, nothing optimised: what the stage sees, for
/// diagnostics (truth vs result) and oracle 12.c. Same input checks as registerFluoroToCT.
double registrationCostAt(const cv::Mat& fixedLineIntegral, const LevelVolumes& volumes, const Mat4& patientToSource,
                          RegistrationStage stage, const FluoroCTRegistrationOptions& options = {});


} // namespace mtfn
