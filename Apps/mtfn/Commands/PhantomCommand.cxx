// mtfn phantom frame|pyramid|torso|all: write the digital phantoms as CTs (HU).
#include "CommandSupport.h"

#include "Core/Error.h"
#include "IO/CaseIO.h"
#include "IO/VolumeIO.h"
#include "Phantom/PhantomGenerator.h"

#include <cmath>
#include <filesystem>
#include <sstream>

namespace mtfn::cli {
namespace {

struct PhantomOptions {
  std::vector<int> size;
  std::vector<double> spacing;
  std::string out, outDir;
  std::string frameFile, pyramidFile;
  bool asFloat = false;
  int supersampling = 4;
  int threads = 0;
};

PhantomGrid gridFrom(const PhantomOptions& o, std::array<int, 3> defSize, Vec3 defSpacing) {
  PhantomGrid g;
  g.size = defSize;
  g.spacing = defSpacing;
  if (!o.size.empty()) {
    g.size = {o.size[0], o.size[1], o.size[2]};
    for (int n : g.size)
      if (n <= 0 || n > 2048) throw InputError("--size: each dimension must be in 1..2048 voxels");
  }
  if (!o.spacing.empty()) g.spacing = Vec3(o.spacing[0], o.spacing[1], o.spacing[2]);
  g.supersampling = o.supersampling;
  g.threads = o.threads;
  return g;
}

/// HU are integers in real CTs; round so the volume can be stored as int16.
void roundHU(VolumeF& v) {
  for (float& x : v.voxels) x = std::nearbyint(x);
}

void save(VolumeF v, const std::string& path, bool asFloat, const std::string& what) {
  if (!asFloat) roundHU(v);
  ScopedTimer t("wrote " + what + " " + path);
  writeVolume(v, path, asFloat ? VoxelType::Float32 : VoxelType::Int16);
}

std::string describe(const PhantomGrid& g) {
  std::ostringstream s;
  s << g.size[0] << "x" << g.size[1] << "x" << g.size[2] << " voxels at " << g.spacing.x() << "x" << g.spacing.y()
    << "x" << g.spacing.z() << " mm";
  return s.str();
}

FrameDefinition frameDef(const PhantomOptions& o) {
  return readFrame(o.frameFile.empty() ? resourcesDir() + "/Frames/MountingFrame19.frame.json" : o.frameFile);
}
PyramidDefinition pyramidDef(const PhantomOptions& o) {
  return readPyramid(o.pyramidFile.empty() ? resourcesDir() + "/Phantoms/Pyramid13.pyramid.json" : o.pyramidFile);
}

// Default grids: the frame and pyramid at 0.5 mm (a typical calibration CT), the torso at
// the paper's 365 x 280 x 797 with 0.8 x 0.8 x 0.5 mm.
const std::array<int, 3> kFrameSize{260, 260, 120}, kPyramidSize{260, 260, 220}, kTorsoSize{365, 280, 797};
const Vec3 kFrameSpacing{0.5, 0.5, 0.5}, kTorsoSpacing{0.8, 0.8, 0.5};

void runFrame(const PhantomOptions& o, const std::string& path) {
  const PhantomGrid g = gridFrom(o, kFrameSize, kFrameSpacing);
  VolumeF v;
  {
    ScopedTimer t("generated mounting-frame phantom, " + describe(g));
    v = generateFramePhantom(frameDef(o), g);
  }
  save(std::move(v), path, o.asFloat, "frame CT");
}

void runPyramid(const PhantomOptions& o, const std::string& path) {
  const PhantomGrid g = gridFrom(o, kPyramidSize, kFrameSpacing);
  const FrameDefinition frame = frameDef(o);
  VolumeF v;
  {
    ScopedTimer t("generated pyramid phantom on the frame, " + describe(g));
    v = generatePyramidPhantom(pyramidDef(o), &frame, g);
  }
  save(std::move(v), path, o.asFloat, "pyramid CT");
}

void runTorso(const PhantomOptions& o, const std::string& path) {
  const PhantomGrid g = gridFrom(o, kTorsoSize, kTorsoSpacing);
  TorsoPhantomInfo info;
  VolumeF v;
  {
    ScopedTimer t("generated torso phantom, " + describe(g));
    v = generateTorsoPhantom(g, &info);
  }
  save(std::move(v), path, o.asFloat, "torso CT");
  namespace fs = std::filesystem;
  const fs::path p(path);
  const std::string stem =
      (p.parent_path() / p.filename().string().substr(0, p.filename().string().find('.'))).string();
  writeTargets(info.stentCrossings, stem + ".stent_targets.csv");
  writeTargets(info.boneTargets, stem + ".bone_targets.csv");
  log("wrote " + std::to_string(info.stentCrossings.size()) + " stent-crossing targets to " + stem +
      ".stent_targets.csv and " + std::to_string(info.boneTargets.size()) + " vertebral targets to " + stem +
      ".bone_targets.csv");
}

void addOptions(CLI::App* sub, PhantomOptions& o, bool needsOut) {
  sub->add_option("--size", o.size, "Grid size NX NY NZ (voxels)")->expected(3);
  sub->add_option("--spacing", o.spacing, "Voxel spacing SX SY SZ (mm)")->expected(3)->check(CLI::PositiveNumber);
  sub->add_option("--supersampling", o.supersampling, "Sub-samples per axis in edge voxels (1-16)")
      ->capture_default_str()
      ->check(CLI::Range(1, 16));
  sub->add_option("--threads", o.threads, "Threads (0 = all cores)")->capture_default_str();
  sub->add_flag("--float", o.asFloat, "Store float32 HU instead of int16");
  if (needsOut) sub->add_option("-o,--out", o.out, "Output volume (.nrrd, .mha, .nii.gz)")->required();
}

void addPhantomCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("phantom", "Write digital phantoms as CT volumes (HU) with partial-volume edges");
  cmd->require_subcommand(1);
  auto opts = std::make_shared<PhantomOptions>();

  auto* frame = cmd->add_subcommand("frame", "The two-layer mounting frame with 19 aluminium fiducials");
  addOptions(frame, *opts, true);
  frame->add_option("--frame", opts->frameFile, "Frame definition (default: Resources/Frames/MountingFrame19)");
  frame->callback([opts] { runFrame(*opts, opts->out); });

  auto* pyr = cmd->add_subcommand("pyramid", "The 13-sphere calibration pyramid standing on the mounting frame");
  addOptions(pyr, *opts, true);
  pyr->add_option("--frame", opts->frameFile, "Frame definition");
  pyr->add_option("--pyramid", opts->pyramidFile, "Pyramid definition (default: Resources/Phantoms/Pyramid13)");
  pyr->callback([opts] { runPyramid(*opts, opts->out); });

  auto* torso =
      cmd->add_subcommand("torso",
                          "Endoleak-like torso: spine, contrast aorta, aneurysm sac, wire stent (LPS); also writes "
                          "<name>.stent_targets.csv and <name>.bone_targets.csv");
  addOptions(torso, *opts, true);
  torso->callback([opts] { runTorso(*opts, opts->out); });

  auto* all = cmd->add_subcommand("all", "All three phantoms at their default sizes into a folder");
  all->add_option("-o,--out-dir", opts->outDir, "Output folder")->required();
  all->add_option("--threads", opts->threads, "Threads (0 = all cores)");
  all->callback([opts] {
    std::filesystem::create_directories(opts->outDir);
    runFrame(*opts, opts->outDir + "/frame_ct.nrrd");
    runPyramid(*opts, opts->outDir + "/pyramid_ct.nrrd");
    runTorso(*opts, opts->outDir + "/torso_ct.nrrd");
  });
}

const CommandRegistration reg{"phantom", &addPhantomCommand};
} // namespace
} // namespace mtfn::cli
