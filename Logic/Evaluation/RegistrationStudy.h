#pragma once
// A registration study (the paper's Tables III/IV, Fig. 6): a list of simulated cases,
// each rendered in memory from ONE shared CT (simulateFluoro + makeCasePoses + target
// sampling), registered by each requested method (registerCase) and evaluated
// (evaluateRegistration) into one row per case and method. Slicer-free and file-free: the
// caller decides what to do with a row (the CLI appends it to a CSV) and which rows are
// already done (resume).
//
// Frames and units as Docs/Conventions.md: mm, degrees only in the case description (as
// CaseScenario), Patient = the CT's LPS space, Source = the C-arm camera.
//
// Pose-only needs a fixed correction T_Patient^FG. It is estimated once from the 'ours'
// result of the study's reference case (correctionFromResult) and applied unchanged to
// every other case, as in the paper ("this step only needs to be performed once").
#include "Case/CaseData.h"
#include "Core/RunControl.h"
#include "Registration/CaseRegistration.h"
#include "Registration/Metrics.h"
#include "Simulation/CaseScenario.h"
#include "Simulation/FluoroSimulator.h"
#include "Volume/Volume.h"

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace mtfn {

/// The detector of the simulated cases (all levels derive from it).
struct StudyDetector {
  int width = 1017, height = 1017; ///< px (the paper's C-arm)
  double pixelSpacing = 0.29;      ///< mm at the detector plane
};

/// One simulated image of a study.
struct StudyCase {
  std::string experiment; ///< "angles" | "sid" | "movement" | "capture-range" | "deepfluoro"
  std::string ct;         ///< label of the CT it was simulated from (for the table and CSV)
  CaseScenario scenario;  ///< angles, SOD, patient movement, init error and its seed
  double sid = 1000;      ///< mm
  double photons = 2000;  ///< expected counts per pixel without attenuation (Poisson noise)
  StudyDetector detector;
  /// The start (init.json) is the truth BEFORE the patient movement, perturbed by the
  /// init error: the registration must recover the movement too (the paper's movement
  /// experiment, where the previous alignment is the start). False: the moved truth,
  /// perturbed (CaseScenario's init).
  bool initBeforeMovement = false;
  bool reference = false; ///< pose-only's correction comes from this case's 'ours' result
  /// The mounting frame is in the image and 'ours' takes the C-arm pose from it (PnP).
  /// False: a DeepFluoro-style image without a frame (cadaver CTs, no fiducials); the C-arm
  /// pose T_FG^Source is given, as that dataset gives its projection matrices, and the
  /// registration starts from it and init.json (the truth perturbed by the init error).
  bool frame = true;
  /// The registration settings (the experiments name the defaults' version, the weighting
  /// and every option given), part of the key so rows registered otherwise are not taken
  /// for these; empty: unnamed.
  std::string variant;
  /// Stable key of the case (with the method, the resume key): every parameter that
  /// changes the image or the start, written out (caseKey()).
  std::string key() const;
};

struct StudyOptions {
  /// Noise, focal spot, frame materials, threads; photons and seed come from each case
  /// (StudyCase::photons, scenario.seed).
  SimulationOptions simulation;
  std::vector<RegistrationMethod> methods{RegistrationMethod::Ours, RegistrationMethod::Naive,
                                          RegistrationMethod::PoseOnly};
  CaseRegistrationOptions registration; ///< per-method settings; `method` is set per row
  /// Fixed targets (Patient mm), e.g. the phantom's stent crossings; only those that project
  /// into the image are used. Empty: bone targets sampled per case (sampleBoneTargets).
  std::vector<Vec3> targets;
  int targetCount = 20; ///< sampled targets per case
  double targetMinHU = 300;
  /// A known pose-only correction (e.g. read back on resume); otherwise it is estimated
  /// from the reference case (see runRegistrationStudy).
  std::optional<Mat4> correctionPatientToFG;
};

/// One row: a case registered by one method and evaluated against its truth.
struct StudyRow {
  StudyCase c;
  RegistrationMethod method = RegistrationMethod::Ours;
  RegistrationStatus status = RegistrationStatus::Ok; ///< the result's, or Failed when the method could not run
  std::vector<std::string> flags;
  int nTargets = 0, fiducialsUsed = 0;
  /// Error of the pose the method started from (ours: PnP x init.json, naive: the nominal
  /// pose, pose-only: its result), mm; absent when there was none.
  std::optional<double> startMtre, startMpd;
  std::optional<double> mTRE, mPD, mRPD, carmRotationErrorDeg, carmTranslationErrorMm;
  std::optional<bool> success;
  std::optional<double> similarityCost;
  std::optional<int> evaluations;
  double seconds = 0;             ///< registration time (excludes rendering)
  std::optional<Mat4> correction; ///< on the reference case's 'ours' row: pose-only's correction
};

/// What a simulated case holds, for callers that keep it (e.g. --keep-cases).
struct SimulatedCase {
  const StudyCase* c = nullptr;
  CaseImage image; ///< fluoro (line integral), carm, frame, init
  CasePoses poses; ///< truth
  std::vector<Vec3> targets;
  std::map<RegistrationMethod, RegistrationResult> results; ///< those run now
};

struct StudyCallbacks {
  /// True when the (case, method) row exists already: it is not run again. A case whose
  /// rows all exist is not rendered.
  std::function<bool(const StudyCase&, RegistrationMethod method)> done;
  /// Called with each new row as soon as it exists (rows of one case in method order).
  std::function<void(const StudyRow&)> row;
  /// Called once per rendered case, after its rows.
  std::function<void(const SimulatedCase&)> simulated;
  /// Progress for the log.
  std::function<void(const std::string&)> log;
};

/// Which correction pose-only used, and from which case.
struct StudyOutcome {
  std::optional<Mat4> correctionPatientToFG;
  std::string correctionCase; ///< the case key, "(given)", or empty when there was none
  /// The study was cancelled (RunControl): the row being registered then was not reported,
  /// nor any after it; the rows reported before are complete.
  bool cancelled = false;
};

/// Run the study on one CT (HU, LPS). Cases are rendered one at a time, the reference case
/// first; level volumes are built once per (SID, SOD, detector). The pose-only correction
/// comes from the reference's 'ours' result when its status is "ok" (PnP unflagged, the
/// registration not suspect); otherwise from the next case whose 'ours' result is and whose
/// patient lies as the reference's (same shift and rotation), and the pose-only rows of the
/// cases before it are done then (their images kept in memory meanwhile). The row that
/// gave the correction carries it (StudyRow::correction). When pose-only is requested, no
/// correction is known and a case's 'ours' row is done already, that 'ours' registration
/// is run again (deterministic, not reported again) to recover it. Pose-only rows that
/// never get a correction have status "failed", flag "no_correction".
/// Throws InputError for bad input (no cases, two reference cases, an SOD >= SID, ...).
/// `control`: progress (the registrations' stages, the fraction over the whole study) and
/// cancellation, polled before each case and each registration and within them
/// (registerCase); a cancelled study returns with `cancelled` set.
StudyOutcome runRegistrationStudy(const VolumeF& ctHU, const FrameDefinition& frame,
                                  const std::vector<StudyCase>& cases, const StudyOptions& options,
                                  const StudyCallbacks& callbacks, const RunControl& control = {});

// ---- Rows as CSV (Docs/Formats.md style: a header line, then one line per row) ----

/// The CSV header (column names, comma-separated, no newline).
std::string studyCsvHeader();
/// One row as a CSV line (no newline); doubles with 12 significant digits.
std::string studyCsvLine(const StudyRow& row);
/// Parse a line written by studyCsvLine; nullopt when it has the wrong number of fields
/// or a field does not parse (a line cut short by an interrupted write).
std::optional<StudyRow> parseStudyCsvLine(const std::string& line);

/// Summary of rows (one method): what the paper's tables report.
struct StudySummary {
  RegistrationMethod method = RegistrationMethod::Ours;
  int n = 0, successes = 0;
  /// Mean +- sd over the successful rows (as the paper's tables: a failure's mPD would
  /// swamp the mean; the success rate reports failures), mm.
  double mpdMean = 0, mpdSd = 0, mrpdMean = 0, mrpdSd = 0, mtreMean = 0, mtreSd = 0;
  double mpdMedianAll = 0;                     ///< median over every row with an mPD (failures included), mm
  double secondsMean = 0, evaluationsMean = 0; ///< over every row (evaluations: rows that have them)
  double successRate() const { return n ? double(successes) / n : 0; }
};
/// Per method, in the order of first appearance in `rows`. A row without an mPD counts as
/// a failure.
std::vector<StudySummary> summarizeStudy(const std::vector<StudyRow>& rows);

} // namespace mtfn
