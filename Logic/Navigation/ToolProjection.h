#pragma once
// 2D navigation (virtual roadmap): a tracked tool drawn on the last fluoroscopic frame,
// u ~ P T_MT^FG T_Tool^MT x_tool (Docs/Conventions.md "Transforms"), and the paper's Table II error metrics.
#include "Geometry/RigidTransform.h"

#include <opencv2/core.hpp>

namespace mtfn {

/// A tool's tip and a point up its shaft, projected (full-resolution px).
struct ProjectedTool {
  Vec2 tip, shaft;
  bool inFront = true; ///< both points in front of the source
};

/// P (3x4, FG -> px), TrackerToFG = T_MT^FG, toolToTracker = T_Tool^MT; tip and shaft
/// points in the tool frame (mm) — the tip from pivot calibration, the shaft point e.g.
/// 50 mm back along the needle axis.
ProjectedTool projectTool(const Mat34& P, const Mat4& trackerToFG, const Mat4& toolToTracker, const Vec3& tipInTool,
                          const Vec3& shaftInTool);

/// Table II of the paper: tip distance in detector-plane mm (Euclidean and signed: x along
/// +u, y along +v), and the unsigned angle between the projected needle directions (deg).
struct RoadmapError {
  double tipDistanceMm = 0;
  Vec2 signedTipMm{0, 0};
  double angleDeg = 0;
};
RoadmapError roadmapError(const ProjectedTool& estimate, const ProjectedTool& truth, const Vec2& pixelSpacing);

/// The overlay a clinician sees: the image (any depth; windowed to 8 bits) in grey with
/// the needle drawn from its shaft point to its tip and a ring at the tip. BGR, 8 bits.
cv::Mat drawRoadmap(const cv::Mat& lineIntegral, const ProjectedTool& tool);

} // namespace mtfn
