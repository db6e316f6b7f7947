#pragma once
// Simulated fluoroscopy for evaluation cases. Deliberately NOT the registration's model,
// or accuracy figures would measure nothing: the patient is projected with the exact
// Siddon tracer (registration uses the trilinear ray caster), through an HU -> mu map
// with a separate air term (registration clamps air to 0), plus the frame's analytic
// line integrals, focal-spot blur of the transmitted intensity and Poisson noise.
#include "Case/CaseData.h"
#include "Simulation/FrameProjector.h"
#include "Volume/Volume.h"

#include <cstdint>
#include <opencv2/core.hpp>

namespace mtfn {

struct SimulationOptions {
  double muWater = 0.0194;         ///< 1/mm at about 70 keV
  double muAir = 0.0194e-3 * 1.29; ///< 1/mm: air is not empty (density 1.29e-3 of water, same mass attenuation)
  double photons = 2000;           ///< expected counts per pixel without attenuation (N0)
  double focalSpot = 0.6;          ///< mm, nominal focal-spot size (FWHM)
  FrameMaterials frame;            ///< the mounting frame's materials; frame.fiducials etc. toggle parts
  bool includeFrame = true;
  bool noise = true;
  /// Also render the image without the fiducials and coil traces (SimulatedFluoro::clean,
  /// ::artifacts): the truth a decomposition is tested against. Costs a second frame pass.
  bool artifactsApart = false;
  std::uint64_t seed = 1;
  int threads = 0; ///< 0 = all cores
};

struct SimulatedFluoro {
  cv::Mat lineIntegral; ///< CV_32F: -ln(counts / N0), noisy (what a detector reports)
  cv::Mat counts;       ///< CV_32F photon counts k >= 1 (the display image, attenuating dark)
  cv::Mat noiseFree;    ///< CV_32F line integral before blur and noise
  /// With artifactsApart: the line integral without the fiducials and coil traces, blurred
  /// like the image, noise-free; and the fiducials' and traces' line integral (unblurred).
  cv::Mat clean, artifacts;
};

/// HU -> mu with an air term: mu = muWater + HU (muWater - muAir) / 1000, clamped >= 0
/// (air maps to muAir, water to muWater).
float huToMuWithAir(float hu, double muWater, double muAir);

/// Render one image. T_Patient^Source and T_FG^Source give the patient and frame poses;
/// the camera gives the detector (any level). Throws InputError on a non-rigid pose, an
/// unusable CT or a source inside the CT; options out of range are an InputError too.
SimulatedFluoro simulateFluoro(const VolumeF& ctHU, const FrameDefinition& frame, const CArmCamera& camera,
                               const Mat4& patientToSource, const Mat4& FGToSource,
                               const SimulationOptions& options = {});

/// Photon counts k >= 1 (CV_32F; k >= 1 so that -ln(k / N0) stays finite) for a relative
/// intensity image I (CV_32F, 1 = unattenuated): Poisson(photons I) per pixel with `noise`,
/// else photons I. One generator per row, seeded from `seed` and the row, so the result does
/// not depend on how the rows are split.
cv::Mat photonCounts(const cv::Mat& intensity, double photons, bool noise, std::uint64_t seed);

/// Std. dev. (px) of the Gaussian focal-spot blur at the detector for an object at
/// `objectDistance` mm from the source: FWHM * (SID / d - 1) / 2.355 / pixel spacing.
double focalSpotBlurSigmaPx(double focalSpot, double sid, double objectDistance, double pixelSpacing);

} // namespace mtfn
