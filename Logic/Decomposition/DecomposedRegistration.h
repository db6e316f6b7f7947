#pragma once
// The fluoro-CT registration on the artifact-free image (`mtfn register --decompose`):
// the C-arm pose from the raw image's fiducials as usual, then the decomposition seeded
// where that pose projects every fiducial, then the intensity registration on the
// artifact-free image, where the fiducials and traces no longer need masking (the plates'
// edges, which the decomposition keeps, still are).
#include "Decomposition/FluoroDecomposition.h"
#include "Registration/CaseRegistration.h"

namespace mtfn {

struct DecomposedRegistrationOptions {
  /// Still mask the fiducials and traces out of the similarity (as on the raw image).
  bool maskRemovedParts = false;
  /// Overrides of the decomposition's options; sizes and trace width come from the pose.
  double blurSigmaPx = 0.7;
};

/// As registerCase, on the artifact-free image. The report's result carries the pose's
/// fields (fiducials used, RMS, flags) and seconds["decompose"]; `decomposition`, when not
/// null, receives the decomposition. When the pose fails, the image is decomposed with
/// detected seeds and the registration falls back as registerCase does. `control` reaches the
/// pose and the registration (progress, cancel: a cancelled call returns status cancelled).
CaseRegistrationReport registerCaseDecomposed(const CaseImage& image, const LevelVolumes* volumes, const Vec3& ctCentre,
                                              const CaseRegistrationOptions& options = {},
                                              const DecomposedRegistrationOptions& decomposed = {},
                                              FluoroDecomposition* decomposition = nullptr,
                                              const RunControl& control = {});

} // namespace mtfn
