#pragma once
// A simulator that varies what the real world varies (issue 11 item 4), beside the
// default one (Simulation/FluoroSimulator.h, unchanged): another FG coil pattern
// (Simulation/CoilPattern.h), the spheres' material, automatic dose control, a scatter
// veil and the detector's MTF. Sphere diameters and the principal point are not here:
// they belong to the frame definition and the camera the caller passes. With every
// variation off, the image is the default simulator's, bit for bit.
#include "Simulation/CoilPattern.h"
#include "Simulation/Distractors.h"
#include "Simulation/FluoroSimulator.h"

#include <optional>
#include <random>

namespace mtfn {

struct ImagingVariations {
  enum class SphereMaterial { Aluminium, Steel, TungstenCarbide } sphereMaterial = SphereMaterial::Aluminium;
  /// Replaces the frame's own coil loops (FrameProjector) when set.
  std::optional<CoilPattern> coils;
  /// Automatic dose control: the tube output rises (never falls) by exp(median L - reference)
  /// where median L is the central quarter's median line integral, at most maxDoseGain, so
  /// thick anatomy is not imaged with a few photons per pixel.
  bool automaticDose = false;
  double doseReferenceLineIntegral = 3.9; ///< ~20 cm of water at mu_water 0.0194 / mm
  double maxDoseGain = 50;
  /// Scatter: a smooth veil of this fraction of the local primary (0.1 - 0.4), the primary
  /// low-passed by a Gaussian of scatterSigmaMm on the detector.
  double scatterFraction = 0;
  double scatterSigmaMm = 40;
  /// Detector blur (scintillator spread; a Gaussian MTF) in px, applied to the detected counts.
  double mtfSigmaPx = 0;
  /// Needles, ECG electrodes, stent wires, loose beads (Simulation/Distractors.h), added to
  /// the line integrals before the dose control and the noise.
  std::vector<Distractor> distractors;
};

/// Effective linear attenuation (1/mm, ~70 keV, beam-hardened) of the sphere materials:
/// aluminium 0.062, steel 0.6, tungsten carbide 5 (a 4 mm WC sphere is nearly opaque).
double sphereMu(ImagingVariations::SphereMaterial material);
const char* sphereMaterialName(ImagingVariations::SphereMaterial material);

/// Variations drawn from the study's ranges: a random coil pattern, a random material,
/// dose control on, scatter 10-40 %, MTF sigma 0.3-1.0 px.
ImagingVariations randomImagingVariations(std::mt19937_64& rng);

/// simulateFluoro with the variations. `photonsUsed`, when given, receives the tube
/// output after the dose control (counts per pixel without attenuation).
SimulatedFluoro simulateVariedFluoro(const VolumeF& ctHU, const FrameDefinition& frame, const CArmCamera& camera,
                                     const Mat4& patientToSource, const Mat4& FGToSource,
                                     const SimulationOptions& options, const ImagingVariations& variations,
                                     double* photonsUsed = nullptr);

} // namespace mtfn
