// mtfn register CASE --method ours|naive|pose-only: fluoroscopy-to-CT registration of a
// case (Docs/Algorithms.md §12) into result.json (Docs/Formats.md).
//   ours      PnP pose of the frame (estimateCArmPose) composed with init.json's
//             PatientToFG, T_Patient^Source = T_FG^Source T_Patient^FG, then the two-level
//             intensity registration. When PnP fails: the naive start, status
//             "fallback_naive", flag "pose_failed".
//   naive     the nominal pose from carm.json's angles (AP when absent) and sod, the CT
//             centre at the isocentre, then the same intensity registration (wider search).
//   pose-only PnP pose composed with a fixed correction (--correction {"PatientToFG": 4x4}),
//             no intensity step.
// Progress goes to stderr (a line per stage and at most two a second). Ctrl-C (SIGINT)
// cancels: the registration stops within a CMA-ES generation or a BOBYQA evaluation, the
// command says "cancelled" and exits 130 without writing a result (a second Ctrl-C kills).
#include "CommandSupport.h"

#include "Core/Error.h"
#include "Core/SignalCancellation.h"
#include "Decomposition/DecomposedRegistration.h"
#include "IO/CaseFolder.h"
#include "IO/CaseIO.h"
#include "IO/ImageIO.h"
#include "IO/JsonFields.h"
#include "IO/VolumeIO.h"
#include "Registration/CaseRegistration.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>

namespace mtfn::cli {
namespace {

/// Progress lines on stderr: one when a stage begins, then at most every half second.
ProgressCallback progressLog() {
  struct State {
    std::string stage;
    std::chrono::steady_clock::time_point last;
  };
  auto st = std::make_shared<State>();
  return [st](const ProgressUpdate& u) {
    const auto now = std::chrono::steady_clock::now();
    const bool newStage = u.stage != st->stage;
    if (!newStage && now - st->last < std::chrono::milliseconds(500)) return;
    st->stage = std::string(u.stage);
    st->last = now;
    std::ostringstream m;
    m << u.stage << ": " << std::lround(100 * u.fraction) << " % done";
    if (u.evaluations > 0) m << ", " << u.evaluations << " evaluations";
    if (!std::isnan(u.bestCost) && u.evaluations > 0) m << ", best cost " << u.bestCost;
    log(m.str());
  };
}

/// Interrupted: nothing is written, the exit code says so.
void reportCancelled(const std::string& method, const ScopedSignalCancellation& ctrlC) {
  const double s = ctrlC.secondsSinceSignal();
  log("register (" + method + "): cancelled" +
      (s >= 0 ? " " + std::to_string(std::lround(1e3 * s)) + " ms after the interrupt" : std::string()) +
      ", no result written");
  setExitCode(Cancelled);
}

struct RegisterOptions {
  std::string caseDir, out, method = "ours", correction, carmPose, maskOut, saveCorrection,
                            maskParts = "fiducials,coils,plates";
  std::string weighting; ///< PGNCC patch weighting of both stages; empty = the default (signal)
  bool json = false, keepFrame = false, decompose = false;
  int threads = 0, population = 0;
  std::vector<double> searchMm; ///< stage 0 half-widths (Source x, y; mm); empty = off
  double basinCheckMm = FluoroCTRegistrationOptions{}.basinCheckMm;
  std::uint64_t seed = 1;
};

void run(const RegisterOptions& o) {
  CaseRegistrationOptions ro;
  ro.method = parseMethod(o.method);
  if (ro.method == RegistrationMethod::PoseOnly && o.correction.empty())
    throw CLI::ValidationError("--correction", "pose-only needs --correction correction.json");
  ScopedTimer total("register (" + o.method + ")");
  const EvaluationCase c = readCase(o.caseDir);
  const std::string out = o.out.empty() ? (std::filesystem::path(o.caseDir) / "result.json").string() : o.out;
  if (!o.correction.empty()) ro.correctionPatientToFG = readInitPose(o.correction);
  if (!o.carmPose.empty()) ro.givenFGToSource = readFGToSource(o.carmPose);
  ro.intensity.seed = o.seed;
  ro.intensity.threads = o.threads;
  if (o.population > 0) ro.intensity.populationSize = ro.naivePopulation = o.population;
  if (!o.searchMm.empty()) ro.intensity.searchHalfWidthMm = Vec2(o.searchMm[0], o.searchMm[1]);
  ro.intensity.basinCheckMm = o.basinCheckMm;
  if (!o.weighting.empty())
    ro.intensity.coarseWeighting = ro.intensity.fineWeighting = parsePatchWeighting(o.weighting);
  ro.maskFrame = !o.keepFrame && o.maskParts != "none";
  ro.mask.fiducials = o.maskParts.find("fiducials") != std::string::npos;
  ro.mask.coils = o.maskParts.find("coils") != std::string::npos;
  ro.mask.plateEdges = o.maskParts.find("plates") != std::string::npos;

  const CaseImage image{c.fluoroLineIntegral, c.carm, c.frame, c.initPatientToFG};
  RunControl control{progressLog(), CancellationToken()};
  const ScopedSignalCancellation ctrlC(control.cancel);
  CaseRegistrationReport rep;
  if (ro.method == RegistrationMethod::PoseOnly) {
    // No intensity step: the CT is not read.
    rep = registerCase(image, nullptr, Vec3::Zero(), ro, control);
  } else {
    const VolumeF ct = readVolume(c.ctPath);
    if (control.cancelled()) return reportCancelled(o.method, ctrlC);
    const auto t = std::chrono::steady_clock::now();
    const LevelVolumes volumes = prepareLevelVolumes(ct, c.carm, ro.intensity, o.threads);
    const double prepare = std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
    rep = o.decompose ? registerCaseDecomposed(image, &volumes, ct.center(), ro, {}, nullptr, control)
                      : registerCase(image, &volumes, ct.center(), ro, control);
    rep.result.seconds["prepare"] = prepare;
  }
  RegistrationResult& r = rep.result;
  // Also when the interrupt came after the registration: the user asked for no result.
  if (r.status == RegistrationStatus::Cancelled || control.cancelled()) return reportCancelled(o.method, ctrlC);
  if (!o.maskOut.empty()) {
    if (rep.intensity && !rep.intensity->mask.empty()) {
      cv::Mat m;
      rep.intensity->mask.convertTo(m, CV_32F);
      writeImage(m, o.maskOut, ImageDepth::UInt8);
    } else log("note: no similarity mask was used, " + o.maskOut + " not written");
  }
  for (const auto& n : rep.notes) log("note: " + n);
  if (rep.intensity) {
    const FluoroCTRegistrationResult& res = *rep.intensity;
    log("coarse: cost " + std::to_string(res.initialCost) + " -> " + std::to_string(res.coarseCost) + ", " +
        std::to_string(res.coarseEvaluations) + " evaluations (" + res.coarseStop + "); fine: cost " +
        std::to_string(res.cost) + ", " + std::to_string(res.fineEvaluations) + " evaluations (" + res.fineStop + ")");
  }
  writeResult(r, out);
  if (!o.saveCorrection.empty()) {
    writeCorrection(correctionFromResult(r), std::filesystem::absolute(o.caseDir).string() + " (" + out + ")",
                    o.saveCorrection);
    log("pose-only correction written to " + o.saveCorrection);
  }
  if (!r.PatientToSource) throw ProcessingError("register (" + o.method + "): no pose, " + rep.notes.back());
  if (o.json) {
    nlohmann::json j = {{"method", methodName(r.method)},
                        {"status", statusName(r.status)},
                        {"flags", r.flags},
                        {"PatientToSource", jsonfields::toJson(*r.PatientToSource)},
                        {"result", out}};
    if (r.FGToSource) j["FGToSource"] = jsonfields::toJson(*r.FGToSource);
    if (r.similarityCost) j["similarity_cost"] = *r.similarityCost;
    if (r.evaluations) j["evaluations"] = *r.evaluations;
    j["seconds"] = r.seconds;
    std::cout << j.dump() << "\n";
  } else {
    std::cout << "register (" << methodName(r.method) << "): status " << statusName(r.status);
    if (r.similarityCost) std::cout << ", cost " << *r.similarityCost << ", " << *r.evaluations << " evaluations";
    std::cout << ", " << r.seconds["total"] << " s, written to " << out << "\n";
  }
  if (r.status != RegistrationStatus::Ok) setExitCode(Flagged);
}

void addRegisterCommand(CLI::App& app) {
  auto o = std::make_shared<RegisterOptions>();
  auto* sub = app.add_subcommand("register", "Register a case's fluoroscopy image to its CT (writes result.json)");
  sub->add_option("case", o->caseDir, "Evaluation case folder")->required()->check(CLI::ExistingDirectory);
  sub->add_option("--method", o->method, "ours | naive | pose-only")
      ->capture_default_str()
      ->check(CLI::IsMember({"ours", "naive", "pose-only"}));
  sub->add_option("-o,--out", o->out, "result.json to write (default CASE/result.json)");
  sub->add_option("--correction", o->correction, "pose-only: {\"PatientToFG\": 4x4} composed with the PnP pose")
      ->check(CLI::ExistingFile);
  sub->add_option("--carm-pose", o->carmPose,
                  "Use this T_FG^Source (the FGToSource of a truth.json or result.json) instead of PnP")
      ->check(CLI::ExistingFile);
  sub->add_option("--seed", o->seed, "CMA-ES seed")->capture_default_str();
  sub->add_option("--population", o->population, "CMA-ES population (0 = the method's default)");
  sub->add_option("--search-mm", o->searchMm,
                  "ours: translation grid before CMA-ES, half-widths along the image's x and y at the CT centre, mm "
                  "(for a patient that may have moved further than the init's error; ~3x slower)")
      ->expected(2)
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--basin-check-mm", o->basinCheckMm,
                  "ours: when CMA-ES ends further than this from the start (in-plane, mm), a second CMA-ES from the "
                  "start mirrored the other way (the neighbouring vertebra's basin); 0 = off")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--weighting", o->weighting,
                  "PGNCC patch weighting: signal (default; patches weighted by the DRR's gradient spread, robust "
                  "to quantum noise) | uniform (xreg's, the paper's)")
      ->check(CLI::IsMember(patchWeightingNames()));
  sub->add_option("--threads", o->threads, "Threads (0 = all cores)");
  sub->add_flag("--keep-frame,--keep-fiducials", o->keepFrame,
                "Do not mask the frame (fiducials, coils, plate edges, projected with the PnP pose) out of the "
                "similarity");
  sub->add_flag("--decompose", o->decompose,
                "Register the artifact-free image: fiducials and coil traces removed by the decomposition "
                "(Docs/Decomposition.md); the C-arm pose still comes from the raw image");
  sub->add_option("--save-correction", o->saveCorrection,
                  "ours: write correction.json (T_Patient^FG) from this result, for pose-only on later images");
  sub->add_option("--mask", o->maskParts,
                  "Frame parts masked out of the similarity: comma-separated fiducials,coils,plates, or none")
      ->capture_default_str()
      ->check([](const std::string& v) {
        if (v == "none") return std::string();
        std::stringstream ss(v);
        std::string part;
        while (std::getline(ss, part, ','))
          if (part != "fiducials" && part != "coils" && part != "plates") return "unknown frame part '" + part + "'";
        return std::string();
      });
  sub->add_option("--mask-out", o->maskOut, "Write the similarity mask used (PNG, 255 = used) for inspection");
  sub->add_flag("--json", o->json, "Print one JSON object on stdout");
  sub->callback([o] { run(*o); });
}

const CommandRegistration reg{"register", &addRegisterCommand};
} // namespace
} // namespace mtfn::cli
