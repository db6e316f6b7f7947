#pragma once
// Things in a fluoroscopic image that are not the frame's spheres but can look like them
// to a blob detector (issue 11 item 1): a needle (shaft and bevelled tip), an ECG
// electrode (the snap's metal ring, its button and the lead wire), a stent's wire mesh
// (two helical families crossing in diamonds) and loose metal beads. Drawn in the
// detector plane as exact chords of their idealised shapes (sizes in mm on the detector,
// the object's magnification included), so the varied simulator (ImagingVariations.h)
// adds them before the dose control and the noise.
#include "Geometry/CArmCamera.h"

#include <opencv2/core.hpp>

#include <random>
#include <vector>

namespace mtfn {

struct Distractor {
  enum class Kind { Needle, EcgElectrode, StentWires, MetalBead } kind = Kind::MetalBead;
  Vec2 uv{0, 0};         ///< px: the needle's tip, the electrode's, stent's or bead's centre
  double angleDeg = 0;   ///< needle shaft (toward its hub) and stent axis direction in the image
  double diameterMm = 4; ///< needle shaft, electrode ring, stent tube, bead (mm on the detector)
  double lengthMm = 60;  ///< needle shaft, stent; the electrode's lead wire
  double wireMm = 0.6;   ///< electrode ring and lead, stent wires (diameter, mm on the detector)
  double mu = 0.6;       ///< 1/mm (steel ~0.6 at ~70 keV, divided by the magnification of the chords)
};

const char* distractorKindName(Distractor::Kind kind);

/// Line-integral image (CV_32F, camera size) of the distractors. Throws InputError for
/// non-positive sizes.
cv::Mat distractorLineIntegral(const std::vector<Distractor>& distractors, const CArmCamera& camera);

/// `count` distractors of `kind` drawn uniformly in the image (a margin of 60 px), sizes
/// from the kind's range: needle 0.9-2.1 mm, electrode ring 8-14 mm, stent 3-10 mm x
/// 15-40 mm with 0.1-0.25 mm wires, beads 1-8 mm.
std::vector<Distractor> randomDistractors(std::mt19937_64& rng, Distractor::Kind kind, int count,
                                          const CArmCamera& camera);

} // namespace mtfn
