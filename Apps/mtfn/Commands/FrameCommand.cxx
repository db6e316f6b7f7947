// mtfn frame check FRAME.json | frame generate: whether a fiducial layout can be matched
// without a prior over the C-arm's views, and a random irregular layout that passes
// (Docs/FrameDesign.md "Checking a layout").
#include "CommandSupport.h"

#include "Core/Error.h"
#include "IO/CaseIO.h"
#include "Pose/FrameLayoutGenerator.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>

namespace mtfn::cli {
namespace {

struct CheckOptions {
  std::string frame, out;
  double sid = 1000, spacing = 0.29, distance = 430, maxAngle = 40, step = 10, margin = 3;
  int width = 1017, height = 1017;
  bool json = false;
  // generate
  std::vector<int> counts{10, 9};
  std::vector<double> planeZ{0, 40};
  double halfExtent = 26, diameter = 4, spacingOnPlane = 13, crossSpacing = 8;
  std::uint64_t seed = 1;
  int attempts = 20;
};

FrameCheckOptions checkOptions(const CheckOptions& o) {
  FrameCheckOptions c;
  c.camera = CArmCamera(o.width, o.height, o.sid, Vec2(o.spacing, o.spacing));
  c.sourceToFrameMm = o.distance;
  c.maxAngleDeg = o.maxAngle;
  c.stepDeg = o.step;
  c.minMarginPx = o.margin;
  return c;
}

nlohmann::json finite(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); }

nlohmann::json reportJson(const FrameCheckReport& r, const FrameCheckOptions& c) {
  const FrameCheckView& w = r.views[r.worst];
  const FrameCheckView& s = r.views[r.closest];
  nlohmann::json planes = nlohmann::json::array();
  for (const auto& p : r.planes)
    planes.push_back({{"spheres", p.members.size()},
                      {"normal", {p.normal.x(), p.normal.y(), p.normal.z()}},
                      {"thickness_mm", p.thicknessMm}});
  return {{"verdict", r.ok() ? "ok" : "refused"},
          {"problems", r.problems},
          {"notes", r.notes},
          {"sid_mm", c.camera.sid()},
          {"pixel_spacing_mm", c.camera.pixelSpacing().x()},
          {"source_to_frame_mm", c.sourceToFrameMm},
          {"views", r.views.size()},
          {"max_angle_deg", c.maxAngleDeg},
          {"worst_margin_px", finite(w.marginPx)},
          {"worst_margin_view", {w.primaryDeg, w.secondaryDeg}},
          {"worst_wrong_spheres", w.wrongPairs},
          {"worst_wrong_mirrored", w.wrongIsMirrored},
          {"smallest_separation_px", finite(s.separationPx)},
          {"smallest_separation_view", {s.primaryDeg, s.secondaryDeg}},
          {"views_with_overlap", r.viewsWithOverlap},
          {"views_without_labelling", r.viewsUnmatched},
          {"flatness", r.flatness},
          {"planes", planes}};
}

void printReport(const FrameCheckReport& r, const FrameCheckOptions& c, const std::string& name) {
  const FrameCheckView& w = r.views[r.worst];
  const FrameCheckView& s = r.views[r.closest];
  std::printf("%s: %zu views within +-%g deg (SID %g mm, %g mm/px, frame %g mm from the source)\n", name.c_str(),
              r.views.size(), c.maxAngleDeg, c.camera.sid(), c.camera.pixelSpacing().x(), c.sourceToFrameMm);
  std::printf("  planes: %zu (", r.planes.size());
  for (size_t k = 0; k < r.planes.size(); ++k) std::printf("%s%zu spheres", k ? ", " : "", r.planes[k].members.size());
  std::printf("); flatness (thickness / extent) %.3f\n", r.flatness);
  if (std::isfinite(w.marginPx))
    std::printf("  worst margin: %.2f px at %+g/%+g deg (a wrong labelling of %zu spheres%s; needs >= %g px)\n",
                w.marginPx, w.primaryDeg, w.secondaryDeg, w.wrongPairs, w.wrongIsMirrored ? ", mirrored image" : "",
                c.minMarginPx);
  else std::printf("  worst margin: no wrong labelling of 6 or more spheres found in any view\n");
  std::printf(
      "  smallest projected separation: %.1f px between blob edges at %+g/%+g deg; blobs overlap in %d of %zu "
      "views (the detector drops merged pairs)\n",
      s.separationPx, s.primaryDeg, s.secondaryDeg, r.viewsWithOverlap, r.views.size());
  for (const auto& n : r.notes) std::printf("  note: %s\n", n.c_str());
  for (const auto& p : r.problems) std::printf("  problem: %s\n", p.c_str());
  std::printf("  verdict: %s\n", r.ok() ? "ok" : "refused");
}

void check(const CheckOptions& o) {
  const FrameDefinition frame = readFrame(o.frame);
  const FrameCheckOptions c = checkOptions(o);
  const FrameCheckReport r = checkFrameLayout(frame, c);
  if (o.json) std::cout << reportJson(r, c).dump(2) << "\n";
  else printReport(r, c, o.frame);
  if (!r.ok()) setExitCode(Flagged);
}

void generate(const CheckOptions& o) {
  if (o.out.empty()) throw InputError("frame generate: --out FRAME.json is required");
  FrameLayoutSpec spec;
  spec.counts = o.counts;
  spec.planeZ = o.planeZ;
  spec.halfExtent = o.halfExtent;
  spec.diameter = o.diameter;
  spec.minSpacing = o.spacingOnPlane;
  spec.minCrossSpacing = o.crossSpacing;
  const FrameDefinition like =
      readFrame(o.frame.empty() ? resourcesDir() + "/Frames/MountingFrame19.frame.json" : o.frame);
  const FrameCheckOptions c = checkOptions(o);
  FrameCheckReport r;
  const FrameDefinition f = proposeFrameLayout(spec, like, o.seed, c, r, o.attempts);
  writeFrame(f, o.out);
  log("wrote " + o.out);
  if (o.json) std::cout << reportJson(r, c).dump(2) << "\n";
  else printReport(r, c, o.out);
}

void addCameraOptions(CLI::App* sub, CheckOptions& o) {
  sub->add_option("--sid", o.sid, "SID (mm) at which margins are stated")->check(CLI::PositiveNumber);
  sub->add_option("--pixel-spacing", o.spacing, "Detector pixel spacing (mm)")->check(CLI::PositiveNumber);
  sub->add_option("--image-size", o.width, "Image width = height (px)")->check(CLI::PositiveNumber);
  sub->add_option("--source-to-frame", o.distance, "Focal spot to the frame's centre (mm)")->check(CLI::PositiveNumber);
  sub->add_option("--max-angle", o.maxAngle, "Views LAO/RAO and CRA/CAU within +- this (deg)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--step", o.step, "Angle step (deg)")->check(CLI::PositiveNumber);
  sub->add_option("--min-margin", o.margin, "Required margin over the best wrong labelling (px)")
      ->check(CLI::NonNegativeNumber);
  sub->add_flag("--json", o.json, "Print one JSON object on stdout");
}

void addFrameCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("frame", "Check a frame's fiducial layout, or generate one that passes");
  cmd->require_subcommand(1);
  auto c = std::make_shared<CheckOptions>();
  auto* chk = cmd->add_subcommand("check",
                                  "Worst-case ambiguity of a layout over the C-arm's views, separation, "
                                  "coplanarity, and a verdict (exit 4 when refused)");
  chk->add_option("frame", c->frame, "FRAME.json (mtfn-frame/1)")->required()->check(CLI::ExistingFile);
  addCameraOptions(chk, *c);
  chk->callback([c] {
    c->height = c->width;
    check(*c);
  });
  auto g = std::make_shared<CheckOptions>();
  auto* gen = cmd->add_subcommand("generate", "A random irregular layout that passes the check, written as FRAME.json");
  gen->add_option("-o,--out", g->out, "FRAME.json to write")->required();
  gen->add_option("--like", g->frame, "Frame whose plates and materials to copy (default the bundled frame)")
      ->check(CLI::ExistingFile);
  gen->add_option("--counts", g->counts, "Spheres per plane, bottom first (default 10 9)");
  gen->add_option("--plane-z", g->planeZ, "z (mm, FG) of each plane (default 0 40)");
  gen->add_option("--half-extent", g->halfExtent, "Centres within +- this in x and y (mm)")->check(CLI::PositiveNumber);
  gen->add_option("--diameter", g->diameter, "Sphere diameter (mm)")->check(CLI::PositiveNumber);
  gen->add_option("--spacing", g->spacingOnPlane, "Minimum distance of two centres on one plane (mm)");
  gen->add_option("--cross-spacing", g->crossSpacing, "Minimum (x, y) distance across planes (mm)");
  gen->add_option("--seed", g->seed, "Random seed (the same seed gives the same layout)");
  gen->add_option("--attempts", g->attempts, "Layouts drawn before giving up")->check(CLI::PositiveNumber);
  addCameraOptions(gen, *g);
  gen->callback([g] {
    g->height = g->width;
    generate(*g);
  });
}

const CommandRegistration reg{"frame", &addFrameCommand};
} // namespace
} // namespace mtfn::cli
