#pragma once
// The registration experiments' designs (the paper's Tables III/IV, Fig. 6): which cases a
// study runs, with their grids, seeds, draws and reference case, as StudyCase lists for
// runRegistrationStudy (Evaluation/RegistrationStudy.h). Deterministic: the same design
// gives the same cases (draws come from the design's first seed). Parameters are checked
// here and named in the messages as `mtfn experiment` spells them (--range, --axis, ...),
// so the message names what to change. Docs/Experiments-Registration.md records the runs.
#include "Evaluation/RegistrationStudy.h"

#include <cstdint>
#include <string>
#include <vector>

namespace mtfn {

/// One experiment's design. Counts left at 0 take the experiment's own: a quick run's
/// or, with `full`, the paper-sized one.
struct StudyDesign {
  /// What every case shares: the CT label, detector, SID, photons, registration variant,
  /// and in `scenario` the SOD, FG depth, init error and the first seed.
  StudyCase base;
  bool full = false;
  std::vector<double> range;               ///< angles: LO HI STEP (deg); sid: LO HI STEP (mm); empty: the default
  int seeds = 0;                           ///< cases per grid point (angles, sid, capture range); 0: default
  int count = 0;                           ///< movement / deepfluoro cases; 0: default
  std::string axis = "both";               ///< angles: lao-rao | cra-cau | both
  std::vector<double> extent{30, 50};      ///< movement: X (left-right) and Z (head-feet) extent, mm
  double maxRotationDeg = 5;               ///< movement: largest rotation
  std::string initFrom = "unmoved";        ///< movement: the start before (unmoved) or after (moved) the movement
  std::vector<double> maxError{20, 10};    ///< capture range: largest init error, mm and deg
  int levels = 0;                          ///< capture range: error levels from 0 to maxError; 0: default
  double angleRange = 25;                  ///< deepfluoro: +- deg on both axes
  std::vector<double> sidRange{900, 1250}; ///< deepfluoro: mm
  bool withFrame = false;                  ///< deepfluoro: render the frame and take the C-arm pose by PnP

  std::uint64_t firstSeed() const { return base.scenario.seed; }
  double sod() const { return base.scenario.sod; } ///< mm
};

/// LO..HI in STEP steps (r = {LO, HI, STEP}), HI included within rounding, each value rounded
/// to 1e-9; at most 1001 points. InputError naming `option`.
std::vector<double> designGrid(const std::vector<double>& r, const std::string& option);

/// LAO-RAO (secondary 0) and CRA-CAU (primary 0) sweeps; the AP case of the LAO-RAO sweep
/// with the first seed is pose-only's reference. Full: -30..30 step 5, 4 seeds (the paper
/// had 54 and 64 images); quick: step 15, 1 seed.
std::vector<StudyCase> angleCases(const StudyDesign& design);

/// SID sweep at AP (SOD fixed: the detector moves); reference: the SID nearest the middle
/// of the range. Full: 900..1250 step 50 mm, 5 seeds (the paper had 38 images); quick: step 150.
std::vector<StudyCase> sidCases(const StudyDesign& design);

/// Patient movements at AP: a shift uniform in the X (left-right) x Z (head-feet) extent
/// on the table, and a rotation of 0..max deg (uniform) about a uniformly random axis
/// through the CT centre, drawn from the first seed; values rounded to 0.01 mm / 0.01 deg. The
/// unmoved patient is the reference ("movement-reference", not in the movement table).
/// By default (initFrom "unmoved") the start is the alignment from before the movement,
/// perturbed by the init error, as in the paper. Full: 31 movements (as the paper); quick: 5.
std::vector<StudyCase> movementCases(const StudyDesign& design);

/// Init-error levels 0..max (mm and deg together) at AP, `seeds` directions each (the
/// scenario seed draws the direction). Full: 11 levels x 10 seeds; quick: 6 levels x 1.
/// Reference: level 0, first seed.
std::vector<StudyCase> captureCases(const StudyDesign& design);

/// DeepFluoro-style (Grupp et al.): primary and secondary uniform in +-angleRange, SID
/// uniform in sidRange (rounded to 1 mm / 0.01 deg), drawn from the first seed. Full: 30
/// images per CT (as the dataset); quick: 4. Reference: the first image.
std::vector<StudyCase> deepFluoroCases(const StudyDesign& design);

} // namespace mtfn
