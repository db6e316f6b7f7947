// mtfn decompose CASE|IMAGE --out DIR: the frame's artefacts (fiducials, coil traces) split
// from a fluoroscopy image: artifact_free.mha, residual.mha (line integrals, float32),
// overview.png, decomposition.json (Docs/Decomposition.md).
#include "CommandSupport.h"

#include "Case/FluoroDomain.h"
#include "Core/Error.h"
#include "Decomposition/DecompositionOverview.h"
#include "Decomposition/FluoroDecomposition.h"
#include "IO/AtomicFile.h"
#include "IO/CaseFolder.h"
#include "IO/CaseIO.h"
#include "IO/ImageIO.h"
#include "IO/ModelFile.h"
#include "Pose/CArmPoseEstimator.h"

#include <nlohmann/json.hpp>

#include <chrono>
#include <filesystem>
#include <iostream>

namespace mtfn::cli {
namespace {

struct DecomposeOptions {
  std::string input, out, carm, frame, model, modelOutput = "artifact-free";
  double modelScale = 1, modelOffset = 0;
  int modelMultiple = 1;
  double blur = 0.7;
  bool noCoils = false, json = false;
};

void run(const DecomposeOptions& o) {
  namespace fs = std::filesystem;
  cv::Mat L;
  std::optional<CArmSpec> carm;
  std::optional<FrameDefinition> frame;
  if (fs::is_directory(o.input)) {
    const EvaluationCase c = readCase(o.input);
    L = c.fluoroLineIntegral;
    carm = c.carm;
    frame = c.frame;
  } else {
    const cv::Mat stored = readImage(o.input);
    if (!o.carm.empty()) {
      carm = readCArm(o.carm);
      L = toLineIntegral(stored, *carm, o.input);
    } else {
      L = stored; // taken as line integrals, as stored
    }
    if (!o.frame.empty()) frame = readFrame(o.frame);
  }
  if (!o.frame.empty() && fs::is_directory(o.input)) frame = readFrame(o.frame);

  FluoroDecomposition d;
  std::string method, seeds;
  const auto t0 = std::chrono::steady_clock::now();
  if (!o.model.empty()) {
    LearnedModelContract c;
    c.output = parseLearnedOutput(o.modelOutput);
    c.inputScale = o.modelScale;
    c.inputOffset = o.modelOffset;
    c.sizeMultiple = o.modelMultiple;
    LearnedDecomposer model = readDecompositionModel(o.model, c);
    d = model.decompose(L);
    method = "learned";
  } else {
    method = "classical";
    DecompositionOptions opts;
    std::optional<Mat4> pose;
    if (carm && frame) {
      // With the geometry: the sizes from it, and the seeds where the PnP pose projects
      // every fiducial (none is missed, none invented); detection when the pose fails.
      try {
        pose = estimateCArmPose(L, carm->camera(), *frame).FGToSource;
      } catch (const ProcessingError& e) {
        log(std::string("note: no C-arm pose (") + e.what() + "); seeding the decomposition by detection");
      }
      opts = decompositionOptionsFor(carm->camera(), *frame, pose);
    }
    opts.blurSigmaPx = o.blur;
    opts.coils = !o.noCoils;
    if (pose) {
      opts.centrePriorPx = 0.5;
      opts.radiusPrior = 0.02;
      d = decomposeFluoro(L, predictedFiducials(*frame, carm->camera(), *pose), SeedKind::Predicted, opts);
      seeds = "pose";
    } else {
      d = decomposeFluoro(L, opts);
      seeds = "detection";
    }
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  fs::create_directories(o.out);
  const fs::path dir(o.out);
  writeImage(d.artifactFree, (dir / "artifact_free.mha").string(), ImageDepth::Float32);
  writeImage(d.residual, (dir / "residual.mha").string(), ImageDepth::Float32);
  writeColorImage(decompositionOverview(L, d), (dir / "overview.png").string());
  nlohmann::json fids = nlohmann::json::array(), traces = nlohmann::json::array();
  for (const DecomposedFiducial& f : d.fiducials)
    fids.push_back({{"uv", {f.model.centre.x(), f.model.centre.y()}},
                    {"diameter_px", 2 * f.model.radiusPx},
                    {"peak", f.model.peak()},
                    {"modelled", f.modelled},
                    {"rms_inside", f.rmsInside}});
  for (const CoilTrace& t : d.coilTraces)
    traces.push_back({{"a", {t.a.x(), t.a.y()}}, {"b", {t.b.x(), t.b.y()}}, {"peak", t.peak}, {"snr", t.snr}});
  nlohmann::json j = {{"format", "mtfn-decomposition/1"},
                      {"method", method},
                      {"flags", d.flags},
                      {"fiducials", fids},
                      {"coil_traces", traces},
                      {"blur_sigma_px", d.blurSigmaPx},
                      {"seconds", seconds},
                      {"artifact_free", (dir / "artifact_free.mha").string()},
                      {"residual", (dir / "residual.mha").string()},
                      {"overview", (dir / "overview.png").string()}};
  if (!seeds.empty()) j["seeds"] = seeds;
  writeTextAtomically((dir / "decomposition.json").string(), j.dump(2) + "\n");
  if (o.json) {
    std::cout << j.dump() << "\n";
  } else {
    std::cout << "decomposition (" << method << (seeds.empty() ? "" : ", seeds from " + seeds)
              << "): " << d.fiducials.size() << " fiducials, " << d.coilTraces.size() << " coil stretches, "
              << seconds * 1e3 << " ms; written to " << o.out << "\n";
    for (const auto& f : d.flags) std::cout << "flag: " << f << "\n";
  }
  const bool flagged = std::any_of(d.flags.begin(), d.flags.end(), [](const std::string& f) {
    return f == "fiducial_inpainted" || f == "no_fiducials";
  });
  if (flagged) setExitCode(Flagged);
}

void addDecomposeCommand(CLI::App& app) {
  auto o = std::make_shared<DecomposeOptions>();
  auto* sub = app.add_subcommand("decompose",
                                 "Split a fluoroscopy image into an artifact-free image and a residual holding the "
                                 "frame's fiducials and coil traces (Docs/Decomposition.md)");
  sub->add_option("input", o->input, "Evaluation case folder, or an image file (line integrals unless --carm)")
      ->required()
      ->check(CLI::ExistingPath);
  sub->add_option("-o,--out", o->out,
                  "Folder to write artifact_free.mha, residual.mha, overview.png, decomposition.json")
      ->required();
  sub->add_option("--carm", o->carm, "carm.json for an image file (its domain and geometry)")->check(CLI::ExistingFile);
  sub->add_option("--frame", o->frame, "frame.json (with --carm: the pose seeds the fiducials)")
      ->check(CLI::ExistingFile);
  sub->add_option("--blur", o->blur, "Blur of the spheres' images (px); negative: fitted per sphere")
      ->capture_default_str();
  sub->add_flag("--no-coils", o->noCoils, "Leave the coil traces in the artifact-free image");
  sub->add_option("--model", o->model, "A learned decomposition (ONNX; contract in Docs/Decomposition.md)")
      ->check(CLI::ExistingFile);
  sub->add_option("--model-output", o->modelOutput, "What the model outputs: artifact-free | residual")
      ->capture_default_str();
  sub->add_option("--model-scale", o->modelScale, "Input normalisation: x = (L - offset) / scale")
      ->capture_default_str();
  sub->add_option("--model-offset", o->modelOffset, "Input normalisation offset")->capture_default_str();
  sub->add_option("--model-multiple", o->modelMultiple, "The model's height and width must be multiples of this")
      ->capture_default_str();
  sub->add_flag("--json", o->json, "Print one JSON object on stdout");
  sub->callback([o] { run(*o); });
}

const CommandRegistration reg{"decompose", &addDecomposeCommand};
} // namespace
} // namespace mtfn::cli
