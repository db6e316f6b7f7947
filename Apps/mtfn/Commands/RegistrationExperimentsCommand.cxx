// mtfn experiment angles | sid | movement | capture-range | deepfluoro: the paper's
// fluoro-CT registration experiments (Table III, Fig. 6, Table IV) on cases simulated in
// memory from shared CTs (Evaluation/RegistrationStudy.h), for the three methods (ours,
// naive, pose-only). Tables on stdout; --csv FILE keeps one row per case and method and
// makes a run resumable (rows already in the file are not run again). Results are recorded
// in Docs/Experiments-Registration.md, plots by Utilities/Plots/registration_experiments.py.
#include "CommandSupport.h"

#include "Core/Error.h"
#include "Evaluation/RegistrationStudy.h"
#include "Evaluation/StudyDesigns.h"
#include "IO/AtomicFile.h"
#include "IO/CaseFolder.h"
#include "IO/CaseIO.h"
#include "IO/StudyCsv.h"
#include "IO/VolumeIO.h"
#include "Phantom/PhantomGenerator.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <set>
#include <sstream>

namespace mtfn::cli {
namespace {

namespace fs = std::filesystem;

struct ExperimentOptions {
  std::vector<std::string> cts;       ///< "phantom" (generated in memory) or CT paths
  std::vector<int> phantomSize;       ///< voxels; default the paper's 365 x 280 x 797
  std::vector<double> phantomSpacing; ///< mm; default 0.8 x 0.8 x 0.5
  bool full = false;
  std::string csv, keepCases, methods, targetsFile;
  std::vector<double> range; ///< angles (deg) or SID (mm): LO HI STEP
  int seeds = 0;             ///< cases per grid point (0: 1 quick, the experiment's full count)
  std::uint64_t seed = 1;
  double initErrorMm = 5, initErrorDeg = 3;
  double photons = 2000;
  int width = 1017, height = 1017;
  double pixelSpacing = 0.29, sid = 1000, sod = 600;
  /// FG below the isocentre, mm. 120 (table top ~100 mm under a supine patient's aorta, the
  /// FG just beneath it) keeps the whole frame in the 1017^2 view up to +-30 deg; at the
  /// simulator's 170 mm default it leaves the field beyond +-20 deg (5 of 19 in view at 30).
  double fgDepth = 120;
  int threads = 0, population = 0, nTargets = 20;
  /// ours' CMA-ES spread per axis (deg, mm; depth twice the mm); 0 = the default (3 deg, 5 mm).
  /// Size it from the expected error: the box is +-4 of it.
  double coarseSigmaDeg = 0, coarseSigmaMm = 0;
  int fineLevel = 0, fineRadius = 0;    ///< stage 2's level and PGNCC patch radius (0: the defaults, 4 and 16)
  double coarseTolX = 0;                ///< CMA-ES tolX in sigmas (0: the default)
  double fineXtol = 0;                  ///< BOBYQA xtol_rel (0: the default)
  std::string weighting, fineWeighting; ///< PGNCC patch weighting, both stages / stage 2 ("": the default, signal)
  /// ours: stage 0's translation grid half-widths (Source x, y; mm). Empty: off, except for
  /// movement, where it covers the movement: half the extent plus the init error.
  std::vector<double> searchMm;
  int count = 0;                      ///< movement / deepfluoro cases (0: the mode's default)
  std::string axis = "both";          ///< angles: lao-rao | cra-cau | both
  std::vector<double> extent{30, 50}; ///< movement: X (left-right) and Z (head-feet) extent, mm
  double maxRotationDeg = 5;
  std::string initFrom = "unmoved";        ///< movement: the start before or after the movement
  std::vector<double> maxError{20, 10};    ///< capture range: largest init error, mm and deg
  int levels = 0;                          ///< capture range: error levels from 0 to maxError
  double angleRange = 25;                  ///< deepfluoro: +- deg on both axes
  std::vector<double> sidRange{900, 1250}; ///< deepfluoro: mm
  bool withFrame = false;                  ///< deepfluoro: render the frame and take the C-arm pose by PnP
};

std::string fmt(double v, int digits = 4) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}

/// The registration options given on the command line, applied to `r` and named in the
/// returned variant (with the defaults' version and the weighting, always): the case key's
/// part that keeps rows registered otherwise from being resumed as these. One place for
/// both, so they cannot drift apart.
std::string applyRegistrationOptions(const ExperimentOptions& o, CaseRegistrationOptions& r) {
  FluoroCTRegistrationOptions& in = r.intensity;
  std::string v;
  auto add = [&](const std::string& name, const std::string& value) {
    v += (v.empty() ? "" : ";") + name + "=" + value;
  };
  if (o.population > 0) {
    in.populationSize = r.naivePopulation = o.population;
    add("pop", std::to_string(o.population));
  }
  if (o.coarseSigmaDeg > 0) {
    in.coarseSigma.head<3>().setConstant(o.coarseSigmaDeg * M_PI / 180);
    add("sdeg", fmt(o.coarseSigmaDeg));
  }
  if (o.coarseSigmaMm > 0) {
    in.coarseSigma.segment<2>(3).setConstant(o.coarseSigmaMm);
    in.coarseSigma[5] = 2 * o.coarseSigmaMm;
    add("smm", fmt(o.coarseSigmaMm));
  }
  if (o.coarseTolX > 0) {
    in.coarseTolX = o.coarseTolX;
    add("tolx", fmt(o.coarseTolX));
  }
  if (o.fineXtol > 0) {
    in.fineXtolRel = o.fineXtol;
    add("fxtol", fmt(o.fineXtol));
  }
  if (o.fineLevel > 0) {
    in.fineLevel = o.fineLevel;
    add("fine", std::to_string(o.fineLevel));
  }
  if (o.fineRadius > 0) {
    in.fineRadius = o.fineRadius;
    add("r", std::to_string(o.fineRadius));
  }
  // The version of the registration defaults, bumped whenever one changes, so rows registered
  // with older defaults are never resumed as today's: 2 = signal weighting, lambda 14, fine
  // r 16, BOBYQA radius 0.02 (rows keyed "w=signal" without it had lambda 10 and r 10).
  add("defaults", "2");
  // The weighting is named even at its default (rows before it carry none).
  if (!o.weighting.empty()) in.coarseWeighting = in.fineWeighting = parsePatchWeighting(o.weighting);
  if (!o.fineWeighting.empty()) in.fineWeighting = parsePatchWeighting(o.fineWeighting);
  add("w", in.coarseWeighting == in.fineWeighting
               ? patchWeightingName(in.fineWeighting)
               : patchWeightingName(in.coarseWeighting) + "/" + patchWeightingName(in.fineWeighting));
  if (!o.searchMm.empty()) {
    in.searchHalfWidthMm = Vec2(o.searchMm[0], o.searchMm[1]);
    add("search", fmt(o.searchMm[0]) + "x" + fmt(o.searchMm[1]));
  }
  return v;
}

/// The common part of every case: detector, SID/SOD, init error, photons, registration variant.
StudyCase baseCase(const ExperimentOptions& o, const std::string& ct) {
  StudyCase c;
  CaseRegistrationOptions unused;
  c.variant = applyRegistrationOptions(o, unused);
  c.ct = ct;
  c.sid = o.sid;
  c.photons = o.photons;
  c.detector = {o.width, o.height, o.pixelSpacing};
  c.scenario.sod = o.sod;
  c.scenario.fgDepth = o.fgDepth;
  c.scenario.initErrorMm = o.initErrorMm;
  c.scenario.initErrorDeg = o.initErrorDeg;
  c.scenario.seed = o.seed;
  return c;
}

/// The experiment's design on the CT labelled `ct` (Evaluation/StudyDesigns.h).
StudyDesign designOf(const ExperimentOptions& o, const std::string& ct) {
  StudyDesign d;
  d.base = baseCase(o, ct);
  d.full = o.full;
  d.range = o.range;
  d.seeds = o.seeds;
  d.count = o.count;
  d.axis = o.axis;
  d.extent = o.extent;
  d.maxRotationDeg = o.maxRotationDeg;
  d.initFrom = o.initFrom;
  d.maxError = o.maxError;
  d.levels = o.levels;
  d.angleRange = o.angleRange;
  d.sidRange = o.sidRange;
  d.withFrame = o.withFrame;
  return d;
}

// ---- CTs: generated or read once, shared by every case ----

struct LoadedCT {
  std::string label, path; ///< path empty for the phantom generated in memory
  VolumeF volume;
  std::vector<Vec3> targets; ///< fixed targets (the phantom's stent crossings), else empty
};

/// The phantom's grid: the quick default, the paper's with --full, or --phantom-size/-spacing.
PhantomGrid phantomGrid(const ExperimentOptions& o) {
  PhantomGrid g;
  if (o.full) { // the paper's endoleak phantom CT
    g.size = {365, 280, 797};
    g.spacing = Vec3(0.8, 0.8, 0.5);
  } else { // the same extent at twice the voxel side: ~6x faster to render and register
    g.size = {183, 140, 399};
    g.spacing = Vec3(1.6, 1.6, 1.0);
  }
  g.threads = o.threads;
  if (!o.phantomSize.empty()) {
    for (int n : o.phantomSize)
      if (n < 8 || n > 2048) throw InputError("--phantom-size: each dimension must be in 8..2048 voxels");
    g.size = {o.phantomSize[0], o.phantomSize[1], o.phantomSize[2]};
  }
  if (!o.phantomSpacing.empty()) {
    for (double s : o.phantomSpacing)
      if (!(s > 0) || !std::isfinite(s)) throw InputError("--phantom-spacing: each spacing must be > 0 mm");
    g.spacing = Vec3(o.phantomSpacing[0], o.phantomSpacing[1], o.phantomSpacing[2]);
  }
  return g;
}

/// The CT's label in tables, keys and --keep-cases folders: a file's stem, or for the
/// phantom its anatomy version and grid (a quick and a full phantom are different CTs).
std::string ctLabel(const std::string& spec, const ExperimentOptions& o) {
  if (spec == "phantom") {
    const PhantomGrid g = phantomGrid(o);
    return "phantom" + std::to_string(kTorsoPhantomVersion) + "-" + std::to_string(g.size[0]) + "x" +
           std::to_string(g.size[1]) + "x" + std::to_string(g.size[2]) + "-" + fmt(g.spacing.x()) + "x" +
           fmt(g.spacing.y()) + "x" + fmt(g.spacing.z());
  }
  std::string stem = fs::path(spec).filename().string();
  if (stem.empty()) stem = fs::path(spec).parent_path().filename().string(); // "folder/"
  for (const char* ext : {".nii.gz", ".nii", ".nrrd", ".nhdr", ".mha", ".mhd"})
    if (stem.size() > std::strlen(ext) && stem.compare(stem.size() - std::strlen(ext), std::string::npos, ext) == 0) {
      stem.resize(stem.size() - std::strlen(ext));
      break;
    }
  return stem.empty() ? "ct" : stem;
}

LoadedCT loadCT(const std::string& spec, const ExperimentOptions& o) {
  LoadedCT ct;
  if (spec == "phantom") {
    const PhantomGrid g = phantomGrid(o);
    TorsoPhantomInfo info;
    ScopedTimer t("generated the torso phantom " + std::to_string(g.size[0]) + "x" + std::to_string(g.size[1]) + "x" +
                  std::to_string(g.size[2]) + " in memory");
    ct.volume = generateTorsoPhantom(g, &info);
    ct.label = ctLabel(spec, o);
    ct.targets = info.stentCrossings; // the paper's targets: stent intersection points
    return ct;
  }
  if (!fs::exists(spec)) throw InputError("--ct " + spec + ": no such file or folder");
  ct.path = fs::absolute(spec).string();
  {
    ScopedTimer t("read CT " + spec);
    ct.volume = readVolume(spec);
  }
  ct.label = ctLabel(spec, o);
  return ct;
}

// ---- --keep-cases: case folders (Docs/Formats.md) for inspection and independent checks ----

std::string caseFolderName(const StudyCase& c) {
  // Readable parameters plus a hash of the full key (unique whatever the parameters).
  std::uint64_t h = 1469598103934665603ull;
  for (char ch : c.key()) h = (h ^ static_cast<unsigned char>(ch)) * 1099511628211ull;
  char b[256];
  std::snprintf(b, sizeof b, "%s-p%g-s%g-sid%g-seed%llu-%08llx", c.experiment.c_str(), c.scenario.primaryDeg,
                c.scenario.secondaryDeg, c.sid, static_cast<unsigned long long>(c.scenario.seed),
                static_cast<unsigned long long>(h & 0xffffffffull));
  return b;
}

void keepCase(const SimulatedCase& sc, const LoadedCT& ct, const std::string& root) {
  const fs::path dir = fs::path(root) / ct.label / caseFolderName(*sc.c);
  fs::create_directories(dir);
  // The CT once per run folder (the in-memory phantom) or the given file, linked, never copied.
  fs::path ctFile;
  if (ct.path.empty()) {
    ctFile = fs::path(root) / (ct.label + "_ct.nrrd");
    if (!fs::exists(ctFile)) {
      ScopedTimer t("wrote the phantom CT once for the kept cases: " + ctFile.string());
      writeVolume(ct.volume, ctFile.string());
    }
  } else {
    ctFile = ct.path;
  }
  CaseFolderContent content;
  content.ctPath = ctFile.string();
  content.carm = sc.image.carm;
  // Line-integral domain as float: registering the kept case sees exactly the study's image.
  content.fluoro = sc.image.fluoroLineIntegral;
  content.frame = sc.image.frame;
  content.initPatientToFG = sc.image.initPatientToFG;
  content.truth = CaseTruth{sc.poses.FGToSource, sc.poses.patientToSource};
  content.targets = sc.targets;
  for (const auto& [m, r] : sc.results) content.results.emplace_back(methodName(m), r);
  writeCase(dir.string(), content);
  const auto& s = sc.c->scenario;
  nlohmann::json j = {
      {"format", "mtfn-study-case/1"},
      {"key", sc.c->key()},
      {"experiment", sc.c->experiment},
      {"ct", ct.path.empty() ? ctFile.string() : ct.path},
      {"primary_deg", s.primaryDeg},
      {"secondary_deg", s.secondaryDeg},
      {"sid", sc.c->sid},
      {"sod", s.sod},
      {"patient_shift", {s.patientShift.x(), s.patientShift.y(), s.patientShift.z()}},
      {"patient_rotation_deg", {s.patientRotationDeg.x(), s.patientRotationDeg.y(), s.patientRotationDeg.z()}},
      {"init_before_movement", sc.c->initBeforeMovement},
      {"init_error_mm", s.initErrorMm},
      {"init_error_deg", s.initErrorDeg},
      {"seed", s.seed},
      {"photons", sc.c->photons},
      {"reference", sc.c->reference},
      {"projector", "siddon"}};
  writeTextAtomically((dir / "study.json").string(), j.dump(2) + "\n");
}

// ---- Tables ----

void printTables(const std::vector<StudyRow>& rows, const std::vector<std::string>& referenceNotes) {
  std::vector<std::string> groups; // experiment x CT, in order of appearance
  for (const StudyRow& r : rows) {
    const std::string g = r.c.experiment + " on " + r.c.ct;
    if (std::find(groups.begin(), groups.end(), g) == groups.end()) groups.push_back(g);
  }
  for (const std::string& g : groups) {
    std::vector<StudyRow> sel;
    for (const StudyRow& r : rows)
      if (r.c.experiment + " on " + r.c.ct == g) sel.push_back(r);
    std::printf("\n%s: %zu rows\n", g.c_str(), sel.size());
    std::printf("%-10s %4s %9s %20s %11s %18s %18s %8s %8s\n", "method", "n", "success", "mPD mm (successes)",
                "mPD median", "mRPD mm", "mTRE mm", "s/case", "evals");
    for (const StudySummary& s : summarizeStudy(sel))
      std::printf("%-10s %4d %8.1f%% %11.3f +- %5.3f %11.3f %9.3f +- %5.3f %9.3f +- %5.3f %8.2f %8.0f\n",
                  methodName(s.method).c_str(), s.n, 100 * s.successRate(), s.mpdMean, s.mpdSd, s.mpdMedianAll,
                  s.mrpdMean, s.mrpdSd, s.mtreMean, s.mtreSd, s.secondsMean, s.evaluationsMean);
  }
  for (const std::string& n : referenceNotes) std::printf("%s\n", n.c_str());
}

// ---- Running one experiment ----

using CaseMaker = std::vector<StudyCase> (*)(const StudyDesign&);

void runExperiment(const ExperimentOptions& o, CaseMaker make, const std::string& name,
                   const std::string& defaultMethods) {
  // Validate everything cheap before generating or reading any CT.
  std::vector<RegistrationMethod> methods;
  {
    std::stringstream ss(o.methods.empty() ? defaultMethods : o.methods);
    std::string m;
    while (std::getline(ss, m, ','))
      if (!m.empty()) methods.push_back(parseMethod(m));
    if (methods.empty()) throw InputError("--methods: no method given");
  }
  if (!(o.photons > 0)) throw InputError("--photons must be > 0");
  if (o.width < 8 || o.height < 8 || o.width > 8192 || o.height > 8192)
    throw InputError("--width/--height must be within 8..8192 px");
  if (!(o.pixelSpacing > 0)) throw InputError("--pixel-spacing must be > 0 mm");
  if (!(o.sod > 0) || !(o.sid > o.sod)) throw InputError("--sod must be > 0 and below --sid");
  if (!std::isfinite(o.fgDepth) || !(o.sod + o.fgDepth < o.sid) || !(o.sod + o.fgDepth > 0))
    throw InputError("--fg-depth: the FG must lie between the source and the detector");
  if (!(o.initErrorMm >= 0) || !(o.initErrorDeg >= 0)) throw InputError("--init-error-mm/-deg must be >= 0");
  if (o.nTargets < 1) throw InputError("--n-targets must be >= 1");
  const std::vector<std::string> cts = o.cts.empty() ? std::vector<std::string>{"phantom"} : o.cts;
  for (const std::string& c : cts)
    if (c != "phantom" && !fs::exists(c)) throw InputError("--ct " + c + ": no such file or folder");
  for (const std::string& c : cts) (void)make(designOf(o, c)); // bad ranges fail here, before any work
  std::vector<Vec3> fixedTargets;
  if (!o.targetsFile.empty()) fixedTargets = readTargets(o.targetsFile);
  const FrameDefinition frame = readFrame(resourcesDir() + "/Frames/MountingFrame19.frame.json");
  if (!o.keepCases.empty()) fs::create_directories(o.keepCases);

  StudyCsv csv(o.csv, "--csv " + o.csv, [](const std::string& m) { log(m); });
  std::vector<StudyRow> runRows; // this run's cases only (done earlier or now)
  std::vector<std::string> referenceNotes;
  for (const std::string& spec : cts) {
    // Skip generating or reading a CT when all its rows are in the CSV already.
    const std::string label = ctLabel(spec, o);
    const std::vector<StudyCase> cases = make(designOf(o, label));
    bool allDone = true;
    for (const StudyCase& c : cases)
      for (RegistrationMethod m : methods) allDone = allDone && csv.done(c, m);

    StudyOptions so;
    so.methods = methods;
    so.simulation.threads = o.threads;
    so.registration.intensity.threads = o.threads;
    so.registration.intensity.seed = o.seed;
    applyRegistrationOptions(o, so.registration);
    if (o.searchMm.empty() && name == "movement") // at AP: patient X is Source x, patient Z (head-feet) Source y
      so.registration.intensity.searchHalfWidthMm =
          Vec2(o.extent[0] / 2 + o.initErrorMm, o.extent[1] / 2 + o.initErrorMm);
    so.targetCount = o.nTargets;
    const bool poseOnly = std::find(methods.begin(), methods.end(), RegistrationMethod::PoseOnly) != methods.end();
    std::string correctionCase;
    if (const auto stored = csv.correction(cases)) {
      so.correctionPatientToFG = stored->first;
      correctionCase = stored->second;
    }
    if (!allDone) {
      LoadedCT ct = loadCT(spec, o);
      so.targets = fixedTargets.empty() ? ct.targets : fixedTargets;
      StudyCallbacks cb;
      cb.done = [&](const StudyCase& c, RegistrationMethod m) { return csv.done(c, m); };
      cb.row = [&](const StudyRow& r) { csv.append(r); };
      cb.log = [](const std::string& m) { log(m); };
      if (!o.keepCases.empty()) cb.simulated = [&](const SimulatedCase& sc) { keepCase(sc, ct, o.keepCases); };
      ScopedTimer t(name + " on " + label + ": " + std::to_string(cases.size()) + " cases");
      const StudyOutcome out = runRegistrationStudy(ct.volume, frame, cases, so, cb);
      if (correctionCase.empty()) correctionCase = out.correctionCase;
    } else {
      log(name + " on " + label + ": every row is in " + o.csv + " already");
    }
    if (poseOnly) {
      std::string designated;
      for (const StudyCase& c : cases)
        if (c.reference) designated = c.key();
      referenceNotes.push_back(
          "pose-only (" + label + "): designated reference " + designated + "; correction T_Patient^FG " +
          (correctionCase.empty()
               ? std::string("not available (no 'ours' result with a PnP pose)")
               : "from the 'ours' result of " +
                     (correctionCase == designated ? std::string("the reference") : correctionCase)));
    }
    std::set<std::string> keys;
    for (const StudyCase& c : cases) keys.insert(c.key());
    for (const StudyRow& r : csv.rows())
      if (keys.count(r.c.key()) &&
          std::any_of(methods.begin(), methods.end(), [&](RegistrationMethod m) { return m == r.method; }))
        runRows.push_back(r);
  }
  // Print in the case order (the CSV holds the reference first and rows of earlier runs).
  std::printf("mtfn experiment %s%s: %zu rows%s\n", name.c_str(), o.full ? " --full" : " (quick)", runRows.size(),
              o.csv.empty() ? "" : (", CSV " + o.csv).c_str());
  printTables(runRows, referenceNotes);
}

void addCommon(CLI::App* sub, ExperimentOptions& o) {
  sub->add_option("--ct", o.cts,
                  "CT(s) to simulate from (repeatable): a CT file/DICOM folder, or 'phantom' = the endoleak-like torso "
                  "generated in memory (default)");
  sub->add_option("--phantom-size", o.phantomSize,
                  "Phantom grid NX NY NZ (default 183 140 399; --full: the paper's 365 280 797)")
      ->expected(3);
  sub->add_option("--phantom-spacing", o.phantomSpacing,
                  "Phantom spacing SX SY SZ, mm (default 1.6 1.6 1.0; --full: 0.8 0.8 0.5)")
      ->expected(3);
  sub->add_flag("--full", o.full, "The paper-sized grid (long; resumable with --csv)");
  sub->add_option("--csv", o.csv, "CSV of rows (one per case and method); rows already in it are not run again");
  sub->add_option("--keep-cases", o.keepCases, "Write each case folder (fluoro, truth, result_<method>.json) here");
  sub->add_option("--methods", o.methods, "Comma-separated: ours,naive,pose-only");
  sub->add_option("--seeds", o.seeds, "Cases per grid point (default 1; --full: the experiment's count)");
  sub->add_option("--seed", o.seed, "First seed (noise, init perturbation, drawn parameters)")->capture_default_str();
  sub->add_option("--init-error-mm", o.initErrorMm, "Init perturbation (translation), mm")->capture_default_str();
  sub->add_option("--init-error-deg", o.initErrorDeg, "Init perturbation (rotation), deg")->capture_default_str();
  sub->add_option("--photons", o.photons, "Photons per pixel without attenuation")->capture_default_str();
  sub->add_option("--width", o.width, "Detector width, px")->capture_default_str();
  sub->add_option("--height", o.height, "Detector height, px")->capture_default_str();
  sub->add_option("--pixel-spacing", o.pixelSpacing, "Detector pixel spacing, mm")->capture_default_str();
  sub->add_option("--sid", o.sid, "SID, mm (where not swept)")->capture_default_str();
  sub->add_option("--sod", o.sod, "Source-isocentre distance, mm")->capture_default_str();
  sub->add_option("--fg-depth", o.fgDepth, "FG origin below (posterior of) the isocentre, mm")->capture_default_str();
  sub->add_option("--targets", o.targetsFile, "targets.csv (Patient mm) instead of the stent crossings / bone samples");
  sub->add_option("--n-targets", o.nTargets, "Bone targets sampled per case (real CTs)")->capture_default_str();
  sub->add_option("--population", o.population, "CMA-ES population (0 = the methods' defaults)");
  sub->add_option("--coarse-sigma-deg", o.coarseSigmaDeg, "ours: CMA-ES spread per rotation axis, deg (default 3)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--coarse-sigma-mm", o.coarseSigmaMm,
                  "ours: CMA-ES spread per in-plane axis, mm, twice that in depth (default 5, 5, 5)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--coarse-tolx", o.coarseTolX,
                  "ours: CMA-ES stops when every spread is below this many sigmas (default 0.15)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--search-mm", o.searchMm,
                  "ours: translation grid before CMA-ES, half-widths Source x y, mm (0 0 = off; default off, "
                  "movement: half the extent plus the init error)")
      ->expected(2)
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--fine-xtol", o.fineXtol,
                  "ours: BOBYQA's final trust radius relative to its initial step (default 0.02)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--fine-level", o.fineLevel, "Stage 2 (BOBYQA) level (default 4)")->check(CLI::Range(1, 16));
  sub->add_option("--fine-radius", o.fineRadius, "Stage 2 PGNCC patch radius, px at its level (default 16)")
      ->check(CLI::Range(1, 64));
  sub->add_option("--weighting", o.weighting,
                  "ours: PGNCC patch weighting of both stages: signal (default: by the DRR's gradient spread) | "
                  "uniform (xreg's)")
      ->check(CLI::IsMember(patchWeightingNames()));
  sub->add_option("--fine-weighting", o.fineWeighting, "ours: the same for stage 2 only")
      ->check(CLI::IsMember(patchWeightingNames()));
  sub->add_option("--threads", o.threads, "Threads (0 = all cores)");
}

void addAngles(CLI::App& parent) {
  auto o = std::make_shared<ExperimentOptions>();
  auto* sub = parent.add_subcommand("angles", "Registration over LAO-RAO and CRA-CAU angles (paper Table III, Fig. 6)");
  addCommon(sub, *o);
  sub->add_option("--range", o->range, "Angles LO HI STEP, deg (default -30 30 15; --full: step 5)")->expected(3);
  sub->add_option("--axis", o->axis, "lao-rao | cra-cau | both")->capture_default_str();
  sub->callback([o] { runExperiment(*o, &angleCases, "angles", "ours,naive,pose-only"); });
}

void addSid(CLI::App& parent) {
  auto o = std::make_shared<ExperimentOptions>();
  auto* sub = parent.add_subcommand("sid", "Registration over SIDs at AP (paper Table III)");
  addCommon(sub, *o);
  sub->add_option("--range", o->range, "SIDs LO HI STEP, mm (default 900 1250 150; --full: step 50)")->expected(3);
  sub->callback([o] { runExperiment(*o, &sidCases, "sid", "ours,naive,pose-only"); });
}

void addMovement(CLI::App& parent) {
  auto o = std::make_shared<ExperimentOptions>();
  auto* sub = parent.add_subcommand("movement", "Registration after patient movement on the table (paper Table III)");
  addCommon(sub, *o);
  sub->add_option("--count", o->count, "Movements (default 5; --full: 31)");
  sub->add_option("--extent", o->extent, "Shift extent X (left-right) Z (head-feet), mm")
      ->expected(2)
      ->capture_default_str();
  sub->add_option("--max-rotation", o->maxRotationDeg, "Largest rotation, deg")->capture_default_str();
  sub->add_option("--init-from", o->initFrom,
                  "unmoved: start from the alignment before the movement (paper); moved: from the moved truth")
      ->capture_default_str();
  sub->callback([o] { runExperiment(*o, &movementCases, "movement", "ours,naive,pose-only"); });
}

void addCapture(CLI::App& parent) {
  auto o = std::make_shared<ExperimentOptions>();
  auto* sub = parent.add_subcommand("capture-range", "Success rate and mPD against the initial error (paper Fig. 6)");
  addCommon(sub, *o);
  sub->add_option("--max-error", o->maxError, "Largest init error MM DEG")->expected(2)->capture_default_str();
  sub->add_option("--levels", o->levels, "Error levels from 0 to the largest (default 6; --full: 11)");
  sub->callback([o] { runExperiment(*o, &captureCases, "capture-range", "ours"); });
}

void addDeepFluoro(CLI::App& parent) {
  auto o = std::make_shared<ExperimentOptions>();
  auto* sub = parent.add_subcommand("deepfluoro", "DeepFluoro-style set on real CTs: mPD, mRPD, mTRE (paper Table IV)");
  addCommon(sub, *o);
  sub->add_option("--count", o->count, "Images per CT (default 4; --full: 30)");
  sub->add_option("--angle-range", o->angleRange, "Primary and secondary within +- this, deg")->capture_default_str();
  sub->add_option("--sid-range", o->sidRange, "SID LO HI, mm")->expected(2)->capture_default_str();
  sub->add_flag("--with-frame", o->withFrame,
                "Render the mounting frame and take the C-arm pose by PnP (default: DeepFluoro's images have no "
                "frame; the C-arm pose is given, as its projection matrices are)");
  sub->callback([o] {
    if (o->cts.empty()) throw InputError("deepfluoro: give the real CT(s) with --ct");
    runExperiment(*o, &deepFluoroCases, "deepfluoro", "ours");
  });
}

const SubcommandRegistration regAngles{"experiment", "angles", &addAngles};
const SubcommandRegistration regSid{"experiment", "sid", &addSid};
const SubcommandRegistration regMovement{"experiment", "movement", &addMovement};
const SubcommandRegistration regCapture{"experiment", "capture-range", &addCapture};
const SubcommandRegistration regDeepFluoro{"experiment", "deepfluoro", &addDeepFluoro};

} // namespace
} // namespace mtfn::cli
