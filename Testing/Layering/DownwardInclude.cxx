// Compiled as part of Detection: its own headers and those of the areas below it compile,
// so the failures of the other probes are the layering's, not a broken probe set-up.
#include "Core/Error.h"
#include "Detection/FiducialDetector.h"
#include "Geometry/CArmCamera.h"

namespace mtfn {
int layeringProbeWidth() { return CArmCamera(4, 4, 1000.0, Vec2(1, 1)).width(); }
} // namespace mtfn
