#pragma once
// FG coil windings as a parameter set, for a simulator that varies what real field
// generators vary (issue 11 item 4): rectangular loops, grids and spirals of thin traces
// in a plane of the FG frame, each trace a cylinder whose line integral across its centre
// at normal incidence is `lineIntegral`. The bundled frame's three square loops
// (Simulation/FrameProjector.h) stay the default simulator's; this is the varied one's.
#include "Geometry/CArmCamera.h"

#include <opencv2/core.hpp>

#include <random>

namespace mtfn {

struct CoilPattern {
  enum class Family { RectangularLoops, Grid, Spiral } family = Family::RectangularLoops;
  double traceWidthMm = 0.8;  ///< 0.3 - 1.5 mm
  double lineIntegral = 0.03; ///< across a trace's centre at normal incidence (0.01 - 0.1)
  double planeZ = -5;         ///< FG z of the traces' plane (mm): 0 - 15 mm below the bottom layer is -15 - 0
  Vec2 centre{0, 0};          ///< FG (x, y) of the pattern's centre (mm)
  double rotationDeg = 0;     ///< in-plane rotation about the centre
  double halfExtent = 55;     ///< the pattern stays within +- this of its centre (mm)
  double pitch = 12;          ///< loops: step of the half-sizes; grid: line spacing; spiral: radial step (mm)
  double innerHalfSize = 20;  ///< loops: the innermost half-width; spiral: the start radius (mm)
  double aspect = 1;          ///< loops: half-height / half-width
  int turns = 3;              ///< loops and spiral turns (the grid fills the extent)
};

/// Distance (mm) in the pattern's plane from FG point (x, y) to the nearest trace centre line.
double distanceToTrace(const CoilPattern& pattern, const Vec2& xy);

/// Line integral image (CV_32F, camera size) of the traces for T_FG^Source: one ray per
/// pixel centre, the chord of the trace's cylinder lengthened by the ray's obliquity. A
/// grid's two line families are on two layers of the board: at a crossing the chords add.
/// Throws InputError for a non-rigid pose or parameters out of range (width or pitch <= 0).
cv::Mat coilLineIntegral(const CoilPattern& pattern, const CArmCamera& camera, const Mat4& FGToSource);

/// A pattern drawn from the ranges above: the family uniformly, width 0.3-1.5 mm, line
/// integral 0.01-0.1, plane 0-15 mm below the bottom layer, centre within +-15 mm, any
/// rotation, pitch 6-16 mm, 2-6 turns.
CoilPattern randomCoilPattern(std::mt19937_64& rng);

} // namespace mtfn
