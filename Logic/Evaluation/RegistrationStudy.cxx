#include "Evaluation/RegistrationStudy.h"

#include "Case/RegistrationStatus.h"
#include "Core/Error.h"
#include "Simulation/TargetSampler.h"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <set>
#include <sstream>

namespace mtfn {
namespace {

using Clock = std::chrono::steady_clock;

std::string num(double v, int digits = 12) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}

std::string opt(const std::optional<double>& v) { return v ? num(*v) : std::string(); }

/// The C-arm spec of a simulated case: what carm.json of a kept case holds.
CArmSpec carmOf(const StudyCase& c) {
  CArmSpec carm;
  carm.width = c.detector.width;
  carm.height = c.detector.height;
  carm.pixelSpacing = Vec2(c.detector.pixelSpacing, c.detector.pixelSpacing);
  carm.sid = c.sid;
  carm.sod = c.scenario.sod;
  // No angles: the naive baseline starts from the default AP view, as in the paper. With
  // the true angles it would start exactly at the truth, since the simulated CT centre
  // sits at the isocentre.
  carm.angles.reset();
  carm.intensity = CArmSpec::Intensity::LineIntegral;
  return carm;
}

/// mTRE and mPD of a start pose against the truth (the "initial error" of the capture range).
void startError(StudyRow& row, const std::vector<Vec3>& targets, const CArmCamera& cam, const Mat4& truth,
                const Mat4& start) {
  if (targets.empty()) return;
  row.startMtre = meanTargetRegistrationError(targets, truth, start);
  try {
    row.startMpd = meanProjectionDistance(targets, truth, start, cam);
  } catch (const InputError&) { // a start so wrong that a target lies behind the source
  }
}

/// runRegistrationStudy's state and steps: the cases in order (the reference first), each
/// rendered, registered by each method still to do and evaluated; the pose-only correction
/// taken from the first clean 'ours' result.
class StudyRunner {
public:
  StudyRunner(const VolumeF& ct, const FrameDefinition& frame, const std::vector<StudyCase>& cases,
              const StudyOptions& o, const StudyCallbacks& cb, const RunControl& control)
      : ct_(ct), frame_(frame), o_(o), cb_(cb), control_(control), centre_(ct.center()) {
    checkCases(cases);
    // The reference first: the other cases' pose-only rows need its correction.
    if (reference_) order_.push_back(reference_);
    for (const StudyCase& c : cases)
      if (&c != reference_) order_.push_back(&c);
    outcome_.correctionPatientToFG = o.correctionPatientToFG;
    if (o.correctionPatientToFG) outcome_.correctionCase = "(given)";
  }

  StudyOutcome run() {
    int index = 0;
    for (const StudyCase* cp : order_) {
      ++index;
      const std::vector<RegistrationMethod> methods = methodsToRun(*cp);
      if (methods.empty()) continue;
      if (stopIfCancelled()) return outcome_;
      SimulatedCase sc = renderCase(*cp, index);

      // Register with each method still to do, evaluate.
      bool waits = false;
      for (size_t j = 0; j < methods.size(); ++j) {
        const RegistrationMethod m = methods[j];
        if (m == RegistrationMethod::PoseOnly && !outcome_.correctionPatientToFG) {
          waits = true; // until a later case gives the correction
          continue;
        }
        const double from = (index - 1 + double(j) / methods.size()) / order_.size();
        const double to = (index - 1 + double(j + 1) / methods.size()) / order_.size();
        if (!registerRow(sc, m, wants(m) && !isDone(*cp, m), control_.part(from, to))) return outcome_;
      }
      if (cb_.simulated) cb_.simulated(sc);
      if (waits) {
        say("  pose-only: waits for a correction (" + correctionNote_ + ")");
        pending_.push_back(std::move(sc));
      }
      if (outcome_.correctionPatientToFG && !pending_.empty()) {
        for (SimulatedCase& p : pending_) {
          say("pose-only of the waiting case " + p.c->key());
          if (!registerRow(p, RegistrationMethod::PoseOnly, true, quiet())) return outcome_;
          if (cb_.simulated) cb_.simulated(p);
        }
        pending_.clear();
      }
    }
    for (SimulatedCase& p : pending_) // "failed", no_correction
      if (!registerRow(p, RegistrationMethod::PoseOnly, true, quiet())) return outcome_;
    return outcome_;
  }

private:
  const VolumeF& ct_;
  const FrameDefinition& frame_;
  const StudyOptions& o_;
  const StudyCallbacks& cb_;
  const RunControl& control_;
  const Vec3 centre_;
  const StudyCase* reference_ = nullptr;
  std::vector<const StudyCase*> order_;
  StudyOutcome outcome_;
  std::string correctionNote_ = "no case's 'ours' result had a PnP pose yet";
  // Level volumes depend on the camera and the SOD only: one set per (SID, SOD, detector).
  std::map<std::string, std::unique_ptr<LevelVolumes>> volumes_;
  // Cases whose pose-only row waits for the correction (the reference's PnP failed): their
  // images stay in memory until a later case's 'ours' result gives one.
  std::vector<SimulatedCase> pending_;

  void checkCases(const std::vector<StudyCase>& cases) {
    if (cases.empty()) throw InputError("registration study: no cases");
    if (o_.methods.empty()) throw InputError("registration study: no methods");
    std::set<std::string> keys;
    for (const StudyCase& c : cases) {
      if (!keys.insert(c.key()).second) throw InputError("registration study: case " + c.key() + " appears twice");
      if (c.scenario.sod >= c.sid)
        throw InputError("registration study: SOD " + num(c.scenario.sod) + " mm must be below the SID " + num(c.sid) +
                         " mm");
      if (c.detector.width < 8 || c.detector.height < 8 || !(c.detector.pixelSpacing > 0))
        throw InputError("registration study: detector must be at least 8 x 8 px with a pixel spacing > 0");
      if (!(c.photons > 0)) throw InputError("registration study: photons must be > 0");
      if (c.reference) {
        if (reference_) throw InputError("registration study: more than one reference case");
        reference_ = &c;
      }
    }
  }

  bool wants(RegistrationMethod m) const {
    return std::find(o_.methods.begin(), o_.methods.end(), m) != o_.methods.end();
  }
  bool isDone(const StudyCase& c, RegistrationMethod m) const { return cb_.done && cb_.done(c, m); }
  void say(const std::string& m) const {
    if (cb_.log) cb_.log(m);
  }
  /// The token without progress: for the pose-only rows done out of the cases' order.
  RunControl quiet() const { return {{}, control_.cancel}; }
  bool stopIfCancelled() {
    if (!control_.cancelled()) return false;
    outcome_.cancelled = true;
    say("cancelled");
    return true;
  }

  /// The methods this case still needs, 'ours' first. Without a correction yet, this case's
  /// 'ours' must run now (again, unreported, when its row exists already) to give one.
  std::vector<RegistrationMethod> methodsToRun(const StudyCase& c) const {
    std::vector<RegistrationMethod> methods;
    for (RegistrationMethod m : o_.methods)
      if (!isDone(c, m)) methods.push_back(m);
    if (methods.empty()) return methods;
    const bool poseOnlyToRun = std::find(methods.begin(), methods.end(), RegistrationMethod::PoseOnly) != methods.end();
    const bool needCorrection = poseOnlyToRun && !outcome_.correctionPatientToFG;
    if (needCorrection && std::find(methods.begin(), methods.end(), RegistrationMethod::Ours) == methods.end())
      methods.insert(methods.begin(), RegistrationMethod::Ours);
    std::stable_sort(methods.begin(), methods.end(), [](RegistrationMethod a, RegistrationMethod b) {
      return a == RegistrationMethod::Ours && b != RegistrationMethod::Ours;
    });
    return methods;
  }

  /// The case rendered in memory: its image, truth and targets.
  SimulatedCase renderCase(const StudyCase& c, int index) const {
    const CArmSpec carm = carmOf(c);
    const CArmCamera cam = carm.camera();
    CasePoses poses = makeCasePoses(c.scenario, centre_);
    if (c.initBeforeMovement) {
      // Same seed, so the same perturbation, applied to the unmoved patient.
      CaseScenario unmoved = c.scenario;
      unmoved.patientShift = Vec3::Zero();
      unmoved.patientRotationDeg = Vec3::Zero();
      poses.initPatientToFG = makeCasePoses(unmoved, centre_).initPatientToFG;
    }
    SimulationOptions so = o_.simulation;
    so.includeFrame = so.includeFrame && c.frame;
    so.photons = c.photons;
    so.seed = c.scenario.seed;
    const auto tr = Clock::now();
    SimulatedCase sc;
    sc.c = &c;
    sc.poses = poses;
    sc.image = CaseImage{simulateFluoro(ct_, frame_, cam, poses.patientToSource, poses.FGToSource, so).lineIntegral,
                         carm, frame_, poses.initPatientToFG};
    for (const Vec3& p : o_.targets)
      if (projectsInsideView(cam, poses.patientToSource, p)) sc.targets.push_back(p);
    if (sc.targets.empty())
      sc.targets = sampleBoneTargets(ct_, cam, poses.patientToSource, o_.targetCount, o_.targetMinHU, c.scenario.seed);
    say("case " + std::to_string(index) + "/" + std::to_string(order_.size()) + " " + c.key() + ": rendered in " +
        num(std::chrono::duration<double>(Clock::now() - tr).count(), 3) + " s, " + std::to_string(sc.targets.size()) +
        " targets");
    return sc;
  }

  /// The level volumes for this case's camera and SOD, built on first use.
  const LevelVolumes& volumesFor(const SimulatedCase& sc) {
    const StudyCase& c = *sc.c;
    const std::string vkey = num(c.sid) + "/" + num(c.scenario.sod) + "/" + std::to_string(c.detector.width) + "x" +
                             std::to_string(c.detector.height) + "@" + num(c.detector.pixelSpacing);
    auto& v = volumes_[vkey];
    if (!v)
      v = std::make_unique<LevelVolumes>(
          prepareLevelVolumes(ct_, sc.image.carm, o_.registration.intensity, o_.registration.intensity.threads));
    return *v;
  }

  void emit(const StudyRow& row, bool report) const {
    if (report && cb_.row) cb_.row(row);
  }

  /// Register the case by one method, evaluate it against the truth and report the row
  /// (unless `report` is false: a re-run for the correction). False when cancelled: the
  /// row is not reported and the study stops.
  bool registerRow(SimulatedCase& sc, RegistrationMethod m, bool report, const RunControl& control) {
    if (stopIfCancelled()) return false;
    const StudyCase& c = *sc.c;
    StudyRow row;
    row.c = c;
    row.method = m;
    row.nTargets = static_cast<int>(sc.targets.size());
    CaseRegistrationOptions ro = o_.registration;
    ro.method = m;
    if (!c.frame) { // no fiducials to find: the C-arm pose is given, nothing to mask
      ro.givenFGToSource = sc.poses.FGToSource;
      ro.maskFrame = false;
    }
    if (m == RegistrationMethod::PoseOnly) {
      if (!outcome_.correctionPatientToFG) {
        row.status = RegistrationStatus::Failed;
        row.flags = {"no_correction"};
        say("  pose-only: no correction (" + correctionNote_ + ")");
        emit(row, report);
        return true;
      }
      ro.correctionPatientToFG = outcome_.correctionPatientToFG;
    }
    const auto t0 = Clock::now();
    CaseRegistrationReport rep;
    try {
      const LevelVolumes* lv = m != RegistrationMethod::PoseOnly ? &volumesFor(sc) : nullptr;
      rep = registerCase(sc.image, lv, centre_, ro, control);
    } catch (const InputError& e) {
      // E.g. a start pose whose DRR misses the CT: this method failed on this case, the
      // study goes on (the row says so).
      row.status = RegistrationStatus::Failed;
      row.flags = {"input_error"};
      say("  " + methodName(row.method) + ": " + e.what());
      row.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
      emit(row, report);
      return true;
    }
    const RegistrationResult& r = rep.result;
    if (r.status == RegistrationStatus::Cancelled) {
      stopIfCancelled();
      return false;
    }
    row.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    row.status = r.status;
    row.flags = r.flags;
    row.fiducialsUsed = static_cast<int>(r.fiducialsUsed.size());
    row.similarityCost = r.similarityCost;
    row.evaluations = r.evaluations;
    evaluateRow(row, sc, m, r);
    takeCorrection(row, c, r);
    std::string notes;
    if (r.status != RegistrationStatus::Ok)
      for (const auto& n : rep.notes) notes += "; " + n;
    say("  " + methodName(row.method) + ": " + statusName(row.status) +
        (row.mPD ? ", mPD " + num(*row.mPD, 3) + " mm" : std::string()) +
        (row.mTRE ? ", mTRE " + num(*row.mTRE, 3) + " mm" : std::string()) + ", " + num(row.seconds, 3) + " s" +
        (report ? "" : " (re-run for the pose-only correction, not reported again)") + notes);
    sc.results[row.method] = r;
    emit(row, report);
    return true;
  }

  /// The errors of the start pose the method used and of its result, against the truth.
  void evaluateRow(StudyRow& row, const SimulatedCase& sc, RegistrationMethod m, const RegistrationResult& r) const {
    const CArmCamera cam = sc.image.carm.camera();
    if (m == RegistrationMethod::PoseOnly) {
      if (r.PatientToSource) startError(row, sc.targets, cam, sc.poses.patientToSource, *r.PatientToSource);
    } else if (m == RegistrationMethod::Ours && r.FGToSource && r.status != RegistrationStatus::FallbackNaive) {
      startError(row, sc.targets, cam, sc.poses.patientToSource, *r.FGToSource * sc.image.initPatientToFG);
    } else {
      startError(row, sc.targets, cam, sc.poses.patientToSource, nominalPatientToSource(sc.image.carm, centre_));
    }
    const RegistrationMetrics met = evaluateRegistration(sc.targets, cam, sc.poses.patientToSource, sc.poses.FGToSource,
                                                         r.PatientToSource, r.FGToSource);
    row.mTRE = met.mTRE;
    row.mPD = met.mPD;
    row.mRPD = met.mRPD;
    row.success = met.success;
    row.carmRotationErrorDeg = met.carmRotationErrorDeg;
    row.carmTranslationErrorMm = met.carmTranslationErrorMm;
  }

  /// Pose-only's correction from this 'ours' result, when none is known yet and it is clean.
  void takeCorrection(StudyRow& row, const StudyCase& c, const RegistrationResult& r) {
    // Another case may stand in for a flagged reference only with the patient where the
    // reference has it: a correction from a moved patient would carry that movement into
    // every pose-only row (seen in the movement experiment: pose-only 3 % instead of 0 %
    // for the right reason).
    const bool samePatient = !reference_ || (c.scenario.patientShift == reference_->scenario.patientShift &&
                                             c.scenario.patientRotationDeg == reference_->scenario.patientRotationDeg);
    if (row.method != RegistrationMethod::Ours || !wants(RegistrationMethod::PoseOnly) ||
        outcome_.correctionPatientToFG || !samePatient)
      return;
    // Only a clean result: a flagged PnP (few fiducials, no DLT, an SID mismatch) or a
    // suspect registration would bias every pose-only row (seen: 4 fiducials matched at
    // LAO 30 gave a correction 20 mm off).
    if (r.status != RegistrationStatus::Ok) {
      std::string flags;
      for (const auto& f : r.flags) flags += (flags.empty() ? "" : ", ") + f;
      correctionNote_ =
          "'ours' of " + c.key() + " has status " + statusName(r.status) + " (" + flags + "), not trusted";
      return;
    }
    try {
      row.correction = correctionFromResult(r);
      outcome_.correctionPatientToFG = row.correction;
      outcome_.correctionCase = c.key();
      if (&c != reference_)
        say("  the reference case gave no pose-only correction; this case's 'ours' result gives it");
    } catch (const InputError& e) {
      correctionNote_ = std::string("'ours' of ") + c.key() + " gives none: " + e.what();
    }
  }
};

} // namespace

std::string StudyCase::key() const {
  // Written with a fixed number of digits, so the same case always gives the same key;
  // '|' and ';' only, never ',' (the key is one CSV field).
  const auto& s = scenario;
  std::ostringstream k;
  auto v3 = [&](const Vec3& v) { return num(v.x(), 10) + ";" + num(v.y(), 10) + ";" + num(v.z(), 10); };
  k << experiment << "|ct=" << ct << "|p=" << num(s.primaryDeg, 10) << "|s=" << num(s.secondaryDeg, 10)
    << "|sid=" << num(sid, 10) << "|sod=" << num(s.sod, 10) << "|iso=" << v3(s.isocentreOffset)
    << "|fg=" << num(s.fgDepth, 10) << "|move=" << v3(s.patientShift) << "|rot=" << v3(s.patientRotationDeg)
    << "|init=" << (initBeforeMovement ? "unmoved" : "moved") << "|err=" << num(s.initErrorMm, 10) << ";"
    << num(s.initErrorDeg, 10) << "|seed=" << s.seed << "|photons=" << num(photons, 10) << "|det=" << detector.width
    << "x" << detector.height << "@" << num(detector.pixelSpacing, 10);
  if (!frame) k << "|frame=none";
  if (!variant.empty()) k << "|reg=" << variant; // last: parseStudyCsvLine takes the rest of the key
  return k.str();
}

StudyOutcome runRegistrationStudy(const VolumeF& ct, const FrameDefinition& frame, const std::vector<StudyCase>& cases,
                                  const StudyOptions& o, const StudyCallbacks& cb, const RunControl& control) {
  return StudyRunner(ct, frame, cases, o, cb, control).run();
}

// ---- CSV ----

namespace {
const std::vector<std::string>& columns() {
  static const std::vector<std::string> c = {"experiment",
                                             "ct",
                                             "key",
                                             "method",
                                             "reference",
                                             "primary_deg",
                                             "secondary_deg",
                                             "sid_mm",
                                             "sod_mm",
                                             "fg_depth_mm",
                                             "iso_offset_x_mm",
                                             "iso_offset_y_mm",
                                             "iso_offset_z_mm",
                                             "shift_x_mm",
                                             "shift_y_mm",
                                             "shift_z_mm",
                                             "rot_x_deg",
                                             "rot_y_deg",
                                             "rot_z_deg",
                                             "init_before_movement",
                                             "init_error_mm",
                                             "init_error_deg",
                                             "seed",
                                             "photons",
                                             "width_px",
                                             "height_px",
                                             "pixel_spacing_mm",
                                             "status",
                                             "flags",
                                             "n_targets",
                                             "fiducials_used",
                                             "start_mTRE_mm",
                                             "start_mPD_mm",
                                             "mTRE_mm",
                                             "mPD_mm",
                                             "mRPD_mm",
                                             "success",
                                             "carm_rotation_error_deg",
                                             "carm_translation_error_mm",
                                             "similarity_cost",
                                             "evaluations",
                                             "seconds",
                                             "correction_PatientToFG"};
  return c;
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char ch : s) {
    if (ch == sep) {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += ch;
    }
  }
  out.push_back(cur);
  return out;
}

bool toDouble(const std::string& s, double& v) {
  if (s.empty()) return false;
  char* end = nullptr;
  v = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size();
}

std::string clean(std::string s) { // no separators inside a field
  for (char& ch : s)
    if (ch == ',' || ch == '\n' || ch == '\r') ch = '_';
  return s;
}
} // namespace

std::string studyCsvHeader() {
  std::string h;
  for (const auto& c : columns()) h += (h.empty() ? "" : ",") + c;
  return h;
}

std::string studyCsvLine(const StudyRow& r) {
  const auto& s = r.c.scenario;
  std::string flags;
  for (const auto& f : r.flags) flags += (flags.empty() ? "" : ";") + clean(f);
  std::string corr;
  if (r.correction)
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 4; ++j) corr += (corr.empty() ? "" : " ") + num((*r.correction)(i, j), 17);
  const std::vector<std::string> f = {clean(r.c.experiment),
                                      clean(r.c.ct),
                                      clean(r.c.key()),
                                      methodName(r.method),
                                      r.c.reference ? "1" : "0",
                                      num(s.primaryDeg),
                                      num(s.secondaryDeg),
                                      num(r.c.sid),
                                      num(s.sod),
                                      num(s.fgDepth),
                                      num(s.isocentreOffset.x()),
                                      num(s.isocentreOffset.y()),
                                      num(s.isocentreOffset.z()),
                                      num(s.patientShift.x()),
                                      num(s.patientShift.y()),
                                      num(s.patientShift.z()),
                                      num(s.patientRotationDeg.x()),
                                      num(s.patientRotationDeg.y()),
                                      num(s.patientRotationDeg.z()),
                                      r.c.initBeforeMovement ? "1" : "0",
                                      num(s.initErrorMm),
                                      num(s.initErrorDeg),
                                      std::to_string(s.seed),
                                      num(r.c.photons),
                                      std::to_string(r.c.detector.width),
                                      std::to_string(r.c.detector.height),
                                      num(r.c.detector.pixelSpacing),
                                      statusName(r.status),
                                      flags,
                                      std::to_string(r.nTargets),
                                      std::to_string(r.fiducialsUsed),
                                      opt(r.startMtre),
                                      opt(r.startMpd),
                                      opt(r.mTRE),
                                      opt(r.mPD),
                                      opt(r.mRPD),
                                      r.success ? (*r.success ? "1" : "0") : "",
                                      opt(r.carmRotationErrorDeg),
                                      opt(r.carmTranslationErrorMm),
                                      opt(r.similarityCost),
                                      r.evaluations ? std::to_string(*r.evaluations) : "",
                                      num(r.seconds),
                                      corr};
  std::string line;
  for (size_t i = 0; i < f.size(); ++i) line += (i ? "," : "") + f[i];
  return line;
}

std::optional<StudyRow> parseStudyCsvLine(const std::string& line) {
  const std::vector<std::string> f = split(line, ',');
  if (f.size() != columns().size()) return std::nullopt;
  auto at = [&](const char* name) -> const std::string& {
    const auto it = std::find(columns().begin(), columns().end(), name);
    return f[static_cast<size_t>(it - columns().begin())];
  };
  bool ok = true;
  auto req = [&](const char* name) {
    double v = 0;
    ok = ok && toDouble(at(name), v);
    return v;
  };
  auto optional = [&](const char* name, std::optional<double>& out) {
    if (at(name).empty()) return;
    double v = 0;
    ok = ok && toDouble(at(name), v);
    out = v;
  };
  // An integer column: a finite whole number within int (a damaged digit can make it
  // anything; casting an out-of-range double to int is undefined).
  auto reqInt = [&](const char* name) {
    const double v = req(name);
    const bool fits = std::isfinite(v) && v == std::floor(v) && std::abs(v) <= std::numeric_limits<int>::max();
    ok = ok && fits;
    return fits ? static_cast<int>(v) : 0;
  };
  auto flag = [&](const char* name) {
    ok = ok && (at(name) == "0" || at(name) == "1");
    return at(name) == "1";
  };
  StudyRow r;
  r.c.experiment = at("experiment");
  r.c.ct = at("ct");
  if (r.c.experiment.empty() || at("key").empty()) return std::nullopt;
  try {
    r.method = parseMethod(at("method"));
    r.status = parseStatus(at("status"));
  } catch (const InputError&) { return std::nullopt; }
  r.c.reference = flag("reference");
  auto& s = r.c.scenario;
  s.primaryDeg = req("primary_deg");
  s.secondaryDeg = req("secondary_deg");
  r.c.sid = req("sid_mm");
  s.sod = req("sod_mm");
  s.fgDepth = req("fg_depth_mm");
  s.isocentreOffset = Vec3(req("iso_offset_x_mm"), req("iso_offset_y_mm"), req("iso_offset_z_mm"));
  s.patientShift = Vec3(req("shift_x_mm"), req("shift_y_mm"), req("shift_z_mm"));
  s.patientRotationDeg = Vec3(req("rot_x_deg"), req("rot_y_deg"), req("rot_z_deg"));
  r.c.initBeforeMovement = flag("init_before_movement");
  s.initErrorMm = req("init_error_mm");
  s.initErrorDeg = req("init_error_deg");
  {
    const std::string& seed = at("seed");
    ok = ok && !seed.empty() && seed.find_first_not_of("0123456789") == std::string::npos;
    std::uint64_t value = 0; // from_chars: a seed beyond 64 bits is a bad line, not an exception
    if (ok) ok = std::from_chars(seed.data(), seed.data() + seed.size(), value).ec == std::errc();
    if (ok) s.seed = value;
  }
  r.c.photons = req("photons");
  r.c.detector.width = reqInt("width_px");
  r.c.detector.height = reqInt("height_px");
  r.c.detector.pixelSpacing = req("pixel_spacing_mm");
  if (!at("flags").empty()) r.flags = split(at("flags"), ';');
  r.nTargets = reqInt("n_targets");
  r.fiducialsUsed = reqInt("fiducials_used");
  optional("start_mTRE_mm", r.startMtre);
  optional("start_mPD_mm", r.startMpd);
  optional("mTRE_mm", r.mTRE);
  optional("mPD_mm", r.mPD);
  optional("mRPD_mm", r.mRPD);
  optional("carm_rotation_error_deg", r.carmRotationErrorDeg);
  optional("carm_translation_error_mm", r.carmTranslationErrorMm);
  optional("similarity_cost", r.similarityCost);
  if (!at("success").empty()) r.success = flag("success");
  if (!at("evaluations").empty()) r.evaluations = reqInt("evaluations");
  r.seconds = req("seconds");
  if (!at("correction_PatientToFG").empty()) {
    const std::vector<std::string> c = split(at("correction_PatientToFG"), ' ');
    if (c.size() != 12) return std::nullopt;
    Mat4 T = Mat4::Identity();
    for (int i = 0; i < 12; ++i) ok = ok && toDouble(c[i], T(i / 4, i % 4));
    r.correction = T;
  }
  if (!ok) return std::nullopt;
  // The frame's absence and the registration variant have no columns of their own: they
  // are read back from the key (the variant is its last part).
  std::string key = at("key");
  if (const size_t v = key.find("|reg="); v != std::string::npos) {
    r.c.variant = key.substr(v + 5);
    key.erase(v);
  }
  r.c.frame = key.find("|frame=none") == std::string::npos;
  // The stored key must be the one these values give: a line from another version, or
  // one whose digits were damaged, is not trusted.
  if (r.c.key() != at("key")) return std::nullopt;
  return r;
}

std::vector<StudySummary> summarizeStudy(const std::vector<StudyRow>& rows) {
  std::vector<StudySummary> out;
  for (const StudyRow& r : rows)
    if (std::none_of(out.begin(), out.end(), [&](const StudySummary& s) { return s.method == r.method; }))
      out.push_back(StudySummary{r.method});
  auto meanSd = [](const std::vector<double>& v, double& mean, double& sd) {
    mean = sd = 0;
    if (v.empty()) return;
    for (double x : v) mean += x;
    mean /= v.size();
    if (v.size() > 1) {
      for (double x : v) sd += (x - mean) * (x - mean);
      sd = std::sqrt(sd / (v.size() - 1));
    }
  };
  for (StudySummary& s : out) {
    std::vector<double> mpdOk, mrpdOk, mtreOk, mpdAll;
    double sec = 0, ev = 0;
    int nev = 0;
    for (const StudyRow& r : rows) {
      if (r.method != s.method) continue;
      ++s.n;
      sec += r.seconds;
      if (r.evaluations) {
        ev += *r.evaluations;
        ++nev;
      }
      if (r.mPD) mpdAll.push_back(*r.mPD);
      if (r.success && *r.success) {
        ++s.successes;
        if (r.mPD) mpdOk.push_back(*r.mPD);
        if (r.mRPD) mrpdOk.push_back(*r.mRPD);
        if (r.mTRE) mtreOk.push_back(*r.mTRE);
      }
    }
    meanSd(mpdOk, s.mpdMean, s.mpdSd);
    meanSd(mrpdOk, s.mrpdMean, s.mrpdSd);
    meanSd(mtreOk, s.mtreMean, s.mtreSd);
    if (!mpdAll.empty()) {
      std::sort(mpdAll.begin(), mpdAll.end());
      const size_t n = mpdAll.size();
      s.mpdMedianAll = n % 2 ? mpdAll[n / 2] : 0.5 * (mpdAll[n / 2 - 1] + mpdAll[n / 2]);
    }
    s.secondsMean = s.n ? sec / s.n : 0;
    s.evaluationsMean = nev ? ev / nev : 0;
  }
  return out;
}

} // namespace mtfn
