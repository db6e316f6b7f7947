#include "Simulation/FluoroSimulator.h"

#include "Core/Error.h"
#include "DRR/AttenuationVolume.h"
#include "DRR/SiddonTracer.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <random>

namespace mtfn {

float huToMuWithAir(float hu, double muWater, double muAir) {
  const double mu = muWater + hu * (muWater - muAir) / 1000.0;
  return mu > 0 ? static_cast<float>(mu) : 0.0f;
}

double focalSpotBlurSigmaPx(double focalSpot, double sid, double objectDistance, double pixelSpacing) {
  if (objectDistance <= 0 || objectDistance >= sid) return 0.0;
  return focalSpot * (sid / objectDistance - 1.0) / 2.3548 / pixelSpacing;
}

SimulatedFluoro simulateFluoro(const VolumeF& ct, const FrameDefinition& frame, const CArmCamera& cam,
                               const Mat4& patientToSource, const Mat4& FGToSource, const SimulationOptions& o) {
  if (!(o.photons >= 1) || !std::isfinite(o.photons)) throw InputError("simulator: photons must be >= 1");
  if (!(o.muWater > 0) || !(o.muAir >= 0) || o.muAir >= o.muWater)
    throw InputError("simulator: need 0 <= mu_air < mu_water");
  if (!(o.focalSpot >= 0)) throw InputError("simulator: focal spot must be >= 0 mm");
  const std::string problem = volumeProblem(ct);
  if (!problem.empty()) throw InputError("simulator: the CT is unusable: " + problem);

  // Patient: exact path lengths through the mu volume.
  VolumeF mu = ct;
  for (float& v : mu.voxels) v = huToMuWithAir(v, o.muWater, o.muAir);
  const AttenuationVolume att = AttenuationVolume::fromMu(mu);
  cv::Mat L = siddonDrr(att, cam, patientToSource, o.threads);
  SimulatedFluoro out;
  cv::Mat withoutArtifacts;
  if (o.artifactsApart) {
    FrameMaterials plain = o.frame;
    plain.fiducials = plain.coils = false;
    withoutArtifacts = o.includeFrame ? L + frameLineIntegral(frame, cam, FGToSource, plain) : L.clone();
  }
  if (o.includeFrame) L += frameLineIntegral(frame, cam, FGToSource, o.frame);
  out.noiseFree = L.clone();

  // Focal-spot blur acts on the transmitted intensity; its width depends on depth, so use
  // the magnification of the patient's centre (the anatomy the registration matches).
  cv::Mat I;
  cv::exp(-L, I);
  const double depth = transformPoint(patientToSource, ct.center()).z();
  const double sigma = focalSpotBlurSigmaPx(o.focalSpot, cam.sid(), depth, cam.pixelSpacing().minCoeff());
  if (sigma > 0.05) cv::GaussianBlur(I, I, cv::Size(0, 0), sigma, sigma, cv::BORDER_REPLICATE);
  if (o.artifactsApart) {
    out.artifacts = out.noiseFree - withoutArtifacts;
    cv::Mat Ic;
    cv::exp(-withoutArtifacts, Ic);
    if (sigma > 0.05) cv::GaussianBlur(Ic, Ic, cv::Size(0, 0), sigma, sigma, cv::BORDER_REPLICATE);
    cv::log(Ic, out.clean);
    out.clean = -out.clean;
  }

  out.counts = photonCounts(I, o.photons, o.noise, o.seed);
  cv::log(out.counts / o.photons, out.lineIntegral);
  out.lineIntegral = -out.lineIntegral;
  return out;
}

cv::Mat photonCounts(const cv::Mat& I, double photons, bool noise, std::uint64_t seed) {
  cv::Mat counts(I.size(), CV_32F);
  // On one thread: std::poisson_distribution calls std::lgamma, which writes the C library's
  // global signgam (glibc: MT-Unsafe race:signgam), a data race when rows are sampled in
  // parallel (ThreadSanitizer, Docs/Reliability.md). 0.16-0.33 s at 1017^2 on the loaded 2-core
  // box, against 12.5 s for the exact render before it: 1-3 %.
  for (int v = 0; v < I.rows; ++v) {
    std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ull + static_cast<std::uint64_t>(v));
    const float* in = I.ptr<float>(v);
    float* k = counts.ptr<float>(v);
    for (int u = 0; u < I.cols; ++u) {
      const double lambda = photons * in[u];
      double count = lambda;
      if (noise) count = lambda > 0 ? static_cast<double>(std::poisson_distribution<long>(lambda)(rng)) : 0.0;
      k[u] = static_cast<float>(std::max(1.0, count));
    }
  }
  return counts;
}

} // namespace mtfn
