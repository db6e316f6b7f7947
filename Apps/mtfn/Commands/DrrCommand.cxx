// mtfn drr: render a DRR (line integrals of mu, CV_32F) of a CT for a C-arm and a pose.
#include "CommandSupport.h"

#include "Core/Error.h"
#include "DRR/AttenuationVolume.h"
#include "DRR/RayCaster.h"
#include "DRR/SiddonTracer.h"
#include "IO/CaseIO.h"
#include "IO/ImageIO.h"
#include "IO/VolumeIO.h"

#include <cstdio>
#include <iostream>

namespace mtfn::cli {
namespace {

struct DrrOptions {
  std::string ct, carm, pose, out;
  int level = 1;
  double step = 0; // 0 = the default step
  int threads = 0;
  double muWater = kMuWater70keV;
  std::vector<int> downsample;
  std::string sampling = "uniform";
  bool exact = false;
};

void run(const DrrOptions& o) {
  const CArmSpec carm = readCArm(o.carm);
  const CArmCamera camera = carm.camera().atLevel(o.level);
  const Mat4 patientToSource = readPatientToSource(o.pose);
  AttenuationOptions ao;
  ao.muWater = o.muWater;
  ao.threads = o.threads;
  if (!o.downsample.empty()) ao.downsample = {o.downsample[0], o.downsample[1], o.downsample[2]};
  AttenuationVolume volume;
  {
    VolumeF ct;
    {
      ScopedTimer t("read CT " + o.ct);
      ct = readVolume(o.ct);
    }
    ScopedTimer t("attenuation volume");
    volume = AttenuationVolume::fromCT(ct, ao);
  }
  cv::Mat drr;
  if (o.exact) {
    ScopedTimer t("exact (Siddon) DRR " + std::to_string(camera.width()) + "x" + std::to_string(camera.height()));
    drr = siddonDrr(volume, camera, patientToSource, o.threads);
  } else {
    RayCastOptions ro;
    ro.threads = o.threads;
    ro.sampling = o.sampling == "voxel-planes" ? RaySampling::VoxelPlanes : RaySampling::Uniform;
    if (o.step > 0) ro.stepMm = o.step;
    const RayCastPlan plan = planRayCast(volume, camera, patientToSource, ro);
    char what[200];
    std::snprintf(what, sizeof what, "DRR %dx%d (level %d, %s sampling, step %.3f mm, %s kernel)", camera.width(),
                  camera.height(), o.level, raySamplingName(plan.sampling), plan.stepMm, simdKernelName(plan.kernel));
    ScopedTimer t(what);
    drr = castDrr(volume, camera, patientToSource, ro);
  }
  writeImage(drr, o.out, ImageDepth::Float32);
  double lo = 0, hi = 0;
  cv::minMaxLoc(drr, &lo, &hi);
  std::cout << "wrote " << o.out << ": " << drr.cols << "x" << drr.rows << " line integrals in [" << lo << ", " << hi
            << "]\n";
}

void addDrrCommand(CLI::App& app) {
  auto o = std::make_shared<DrrOptions>();
  auto* sub = app.add_subcommand(
      "drr",
      "Render a DRR: line integrals of mu (mu * mm) from the focal spot to each pixel, as a float image.\n"
      "The image is in the camera's own orientation (carm.json's flip is not applied).");
  sub->add_option("--ct", o->ct, "CT in HU: NRRD, MHA, NIfTI or a DICOM folder")->required()->check(CLI::ExistingPath);
  sub->add_option("--carm", o->carm, "carm.json: image size, pixel spacing, SID, principal point")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--pose", o->pose, "JSON with \"PatientToSource\" (4x4; truth.json qualifies)")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("-o,--out", o->out, "Output image (.mha float32, or .tif)")->required();
  sub->add_option("--level", o->level, "Pyramid level k (1, 2, 4, 8, ...): k x k pixels per DRR pixel")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  sub->add_option("--step", o->step, "Sampling step along the ray, mm (default: the smallest voxel spacing)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--sampling", o->sampling, "uniform (trilinear every --step mm) or voxel-planes (Joseph)")
      ->capture_default_str()
      ->check(CLI::IsMember({"uniform", "voxel-planes"}));
  sub->add_option("--downsample", o->downsample, "Block-average the CT by FX FY FZ voxels first")
      ->expected(3)
      ->check(CLI::PositiveNumber);
  sub->add_option("--mu-water", o->muWater, "mu of water, 1/mm (mu = mu_water max(0, 1 + HU/1000))")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  sub->add_flag("--exact", o->exact, "Exact path lengths (Siddon-Jacobs) instead of ray marching; slow");
  sub->add_option("--threads", o->threads, "Threads (0 = all cores)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  sub->callback([o] { run(*o); });
}

const CommandRegistration reg{"drr", &addDrrCommand};
} // namespace
} // namespace mtfn::cli
