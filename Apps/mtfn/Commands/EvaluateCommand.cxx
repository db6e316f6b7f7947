// mtfn evaluate CASE result.json: registration errors against the case's truth.json
// (Docs/Formats.md; Docs/Algorithms.md §14). Prints one JSON object on stdout.
#include "CommandSupport.h"

#include "Core/Error.h"
#include "IO/CaseFolder.h"
#include "IO/CaseIO.h"
#include "Registration/Metrics.h"

#include <nlohmann/json.hpp>

#include <iostream>

namespace mtfn::cli {
namespace {

struct EvaluateOptions {
  std::string caseDir, result;
};

void run(const EvaluateOptions& o) {
  const EvaluationCase c = readCase(o.caseDir);
  if (!c.truth) throw InputError(o.caseDir + ": no truth.json in the case, nothing to evaluate against");
  const RegistrationResult r = readResult(o.result);
  if (!r.PatientToSource && !r.FGToSource)
    throw InputError(o.result + ": neither PatientToSource nor FGToSource to evaluate");
  if (r.PatientToSource && c.targets.empty())
    log("no targets.csv in " + o.caseDir + ": mTRE, mPD, mRPD and success are omitted");
  const RegistrationMetrics m = evaluateRegistration(c.targets, c.carm.camera(), c.truth->PatientToSource,
                                                     c.truth->FGToSource, r.PatientToSource, r.FGToSource);
  nlohmann::json j = nlohmann::json::object();
  if (m.mTRE) j["mTRE_mm"] = *m.mTRE;
  if (m.mPD) j["mPD_mm"] = *m.mPD;
  if (m.mRPD) j["mRPD_mm"] = *m.mRPD;
  if (m.success) j["success"] = *m.success;
  if (m.carmRotationErrorDeg) j["carm_rotation_error_deg"] = *m.carmRotationErrorDeg;
  if (m.carmTranslationErrorMm) j["carm_translation_error_mm"] = *m.carmTranslationErrorMm;
  j["n_targets"] = m.nTargets;
  std::cout << j.dump() << "\n";
}

void addEvaluateCommand(CLI::App& app) {
  auto o = std::make_shared<EvaluateOptions>();
  auto* sub = app.add_subcommand("evaluate", "Errors of a result.json against the case's truth.json (prints JSON)");
  sub->add_option("case", o->caseDir, "Evaluation case folder (with truth.json, targets.csv)")
      ->required()
      ->check(CLI::ExistingDirectory);
  sub->add_option("result", o->result, "result.json to evaluate")->required()->check(CLI::ExistingFile);
  sub->callback([o] { run(*o); });
}

const CommandRegistration reg{"evaluate", &addEvaluateCommand};
} // namespace
} // namespace mtfn::cli
