// mtfn project-matrix: DLT from given 2D-3D pairs, its decomposition, and with a C-arm
// description also the PnP pose.
#include "CommandSupport.h"

#include "Core/Error.h"
#include "IO/CaseIO.h"
#include "IO/JsonFields.h"
#include "Pose/PnP.h"
#include "Pose/ProjectionDlt.h"

#include <fstream>
#include <iostream>
#include <sstream>

namespace mtfn::cli {
namespace {

struct ProjectOptions {
  std::string points, carm;
};

/// pairs.csv: header "u,v,x,y,z" (u, v in px; x, y, z in mm).
void readPairs(const std::string& path, std::vector<Vec2>& uv, std::vector<Vec3>& X) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open the file (missing or unreadable)");
  std::string line;
  std::getline(in, line);
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (line != "u,v,x,y,z") throw InputError(path + ": line 1: expected the header \"u,v,x,y,z\"");
  for (int n = 2; std::getline(in, line); ++n) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    std::stringstream s(line);
    std::vector<double> v;
    for (std::string cell; std::getline(s, cell, ',');) {
      try {
        size_t used = 0;
        v.push_back(std::stod(cell, &used));
        if (cell.find_first_not_of(" \t", used) != std::string::npos) throw std::invalid_argument(cell);
      } catch (const std::exception&) {
        throw InputError(path + ": line " + std::to_string(n) + ": \"" + cell + "\" is not a number");
      }
      if (!std::isfinite(v.back())) throw InputError(path + ": line " + std::to_string(n) + ": non-finite value");
    }
    if (v.size() != 5) throw InputError(path + ": line " + std::to_string(n) + ": expected 5 numbers u,v,x,y,z");
    uv.emplace_back(v[0], v[1]);
    X.emplace_back(v[2], v[3], v[4]);
  }
}

void run(const ProjectOptions& o) {
  std::vector<Vec2> uv;
  std::vector<Vec3> X;
  readPairs(o.points, uv, X);
  const DltResult dlt = estimateProjectionDlt(uv, X);
  const CameraDecomposition d = decomposeProjection(dlt.P, X.front());
  nlohmann::json j = {{"P", jsonfields::toJson(dlt.P)},
                      {"K", jsonfields::toJson(d.K)},
                      {"R", jsonfields::toJson(d.R)},
                      {"t", {d.t.x(), d.t.y(), d.t.z()}},
                      {"source_position", {d.centre.x(), d.centre.y(), d.centre.z()}},
                      {"rms_px", dlt.rmsPx},
                      {"n_points", uv.size()},
                      {"mirrored", d.mirrored}};
  if (!o.carm.empty()) {
    const CArmSpec carm = readCArm(o.carm);
    const CArmCamera cam = carm.camera();
    const PnPResult p = solvePnP(uv, X, cam);
    j["FGToSource"] = jsonfields::toJson(p.XToSource);
    j["pnp_rms_px"] = p.rmsPx;
    j["dlt_sid_mm"] = 0.5 * (d.K(0, 0) * cam.pixelSpacing().x() + d.K(1, 1) * cam.pixelSpacing().y());
    j["nominal_sid_mm"] = cam.sid();
  }
  std::cout << j.dump(2) << "\n";
  if (d.mirrored) {
    log("the pairs describe a mirrored image: R is left-handed; flip the image (carm.json \"flip\")");
    setExitCode(Flagged);
  }
}

void addProjectMatrixCommand(CLI::App& app) {
  auto o = std::make_shared<ProjectOptions>();
  auto* sub =
      app.add_subcommand("project-matrix", "DLT projection matrix from 2D-3D pairs (CSV u,v,x,y,z), decomposed");
  sub->add_option("--points", o->points, "pairs.csv with header u,v,x,y,z (px, mm)")->required();
  sub->add_option("--carm", o->carm, "carm.json: also solve PnP with its nominal intrinsics");
  sub->callback([o] { run(*o); });
}

const CommandRegistration reg{"project-matrix", &addProjectMatrixCommand};
} // namespace
} // namespace mtfn::cli
