#include "Simulation/ImagingVariations.h"

#include "Core/Error.h"
#include "DRR/AttenuationVolume.h"
#include "DRR/SiddonTracer.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace mtfn {

double sphereMu(ImagingVariations::SphereMaterial m) {
  switch (m) {
    case ImagingVariations::SphereMaterial::Aluminium: return 0.062;
    case ImagingVariations::SphereMaterial::Steel: return 0.6;
    case ImagingVariations::SphereMaterial::TungstenCarbide: return 5.0;
  }
  return 0.062;
}

const char* sphereMaterialName(ImagingVariations::SphereMaterial m) {
  switch (m) {
    case ImagingVariations::SphereMaterial::Aluminium: return "aluminium";
    case ImagingVariations::SphereMaterial::Steel: return "steel";
    case ImagingVariations::SphereMaterial::TungstenCarbide: return "tungsten-carbide";
  }
  return "?";
}

ImagingVariations randomImagingVariations(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> U(0, 1);
  ImagingVariations v;
  v.sphereMaterial = static_cast<ImagingVariations::SphereMaterial>(std::min(2, int(3 * U(rng))));
  v.coils = randomCoilPattern(rng);
  v.automaticDose = true;
  v.scatterFraction = 0.1 + 0.3 * U(rng);
  v.mtfSigmaPx = 0.3 + 0.7 * U(rng);
  return v;
}

namespace {

/// Median of the central quarter (half the width and height) of an image.
double centralMedian(const cv::Mat& L) {
  const cv::Mat c = L(cv::Rect(L.cols / 4, L.rows / 4, std::max(1, L.cols / 2), std::max(1, L.rows / 2)));
  std::vector<float> v;
  v.reserve(size_t(c.total()));
  for (int r = 0; r < c.rows; ++r) v.insert(v.end(), c.ptr<float>(r), c.ptr<float>(r) + c.cols);
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

/// A Gaussian low-pass of sigma px computed on an 8x smaller copy: the veil is smooth, and a
/// full-resolution kernel of ~140 px sigma would cost seconds.
cv::Mat smoothVeil(const cv::Mat& I, double sigmaPx) {
  const int k = 8;
  cv::Mat small, out;
  cv::resize(I, small, cv::Size(std::max(1, I.cols / k), std::max(1, I.rows / k)), 0, 0, cv::INTER_AREA);
  cv::GaussianBlur(small, small, cv::Size(0, 0), std::max(0.5, sigmaPx / k), 0, cv::BORDER_REPLICATE);
  cv::resize(small, out, I.size(), 0, 0, cv::INTER_LINEAR);
  return out;
}

} // namespace

SimulatedFluoro simulateVariedFluoro(const VolumeF& ct, const FrameDefinition& frame, const CArmCamera& cam,
                                     const Mat4& patientToSource, const Mat4& FGToSource, const SimulationOptions& o,
                                     const ImagingVariations& var, double* photonsUsed) {
  if (!(o.photons >= 1) || !std::isfinite(o.photons)) throw InputError("simulator: photons must be >= 1");
  if (!(o.muWater > 0) || !(o.muAir >= 0) || o.muAir >= o.muWater)
    throw InputError("simulator: need 0 <= mu_air < mu_water");
  if (!(o.focalSpot >= 0)) throw InputError("simulator: focal spot must be >= 0 mm");
  if (!(var.scatterFraction >= 0) || !(var.mtfSigmaPx >= 0) || !(var.scatterSigmaMm > 0) || !(var.maxDoseGain >= 1))
    throw InputError("simulator: need scatter fraction >= 0, MTF sigma >= 0, scatter sigma > 0, dose gain >= 1");
  const std::string problem = volumeProblem(ct);
  if (!problem.empty()) throw InputError("simulator: the CT is unusable: " + problem);

  // The default simulator's steps (FluoroSimulator.cxx), with the variations inserted.
  VolumeF mu = ct;
  for (float& v : mu.voxels) v = huToMuWithAir(v, o.muWater, o.muAir);
  const AttenuationVolume att = AttenuationVolume::fromMu(mu);
  cv::Mat L = siddonDrr(att, cam, patientToSource, o.threads);
  if (o.includeFrame) {
    FrameMaterials m = o.frame;
    if (var.sphereMaterial != ImagingVariations::SphereMaterial::Aluminium)
      m.muAluminium = sphereMu(var.sphereMaterial);
    if (var.coils) m.coils = false;
    L += frameLineIntegral(frame, cam, FGToSource, m);
    if (var.coils) L += coilLineIntegral(*var.coils, cam, FGToSource);
  }
  if (!var.distractors.empty()) L += distractorLineIntegral(var.distractors, cam);

  SimulatedFluoro out;
  out.noiseFree = L.clone();

  cv::Mat I;
  cv::exp(-L, I);
  const double depth = transformPoint(patientToSource, ct.center()).z();
  const double sigma = focalSpotBlurSigmaPx(o.focalSpot, cam.sid(), depth, cam.pixelSpacing().minCoeff());
  if (sigma > 0.05) cv::GaussianBlur(I, I, cv::Size(0, 0), sigma, sigma, cv::BORDER_REPLICATE);
  if (var.scatterFraction > 0)
    I += var.scatterFraction * smoothVeil(I, var.scatterSigmaMm / cam.pixelSpacing().minCoeff());

  double photons = o.photons;
  if (var.automaticDose)
    photons *= std::clamp(std::exp(centralMedian(L) - var.doseReferenceLineIntegral), 1.0, var.maxDoseGain);
  if (photonsUsed) *photonsUsed = photons;

  out.counts = photonCounts(I, photons, o.noise, o.seed);
  if (var.mtfSigmaPx > 0.05) {
    cv::GaussianBlur(out.counts, out.counts, cv::Size(0, 0), var.mtfSigmaPx, var.mtfSigmaPx, cv::BORDER_REPLICATE);
    cv::max(out.counts, 1.0f, out.counts);
  }
  cv::log(out.counts / photons, out.lineIntegral);
  out.lineIntegral = -out.lineIntegral;
  return out;
}

} // namespace mtfn
