#include "Navigation/ToolProjection.h"

#include "Case/DisplayWindow.h"
#include "Geometry/CArmCamera.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace mtfn {

ProjectedTool projectTool(const Mat34& P, const Mat4& trackerToFG, const Mat4& toolToTracker, const Vec3& tipInTool,
                          const Vec3& shaftInTool) {
  const Mat4 toolToFG = trackerToFG * toolToTracker;
  const Vec3 tip = transformPoint(toolToFG, tipInTool), shaft = transformPoint(toolToFG, shaftInTool);
  ProjectedTool t;
  t.inFront = (P * tip.homogeneous()).z() > 0 && (P * shaft.homogeneous()).z() > 0;
  t.tip = projectWith(P, tip);
  t.shaft = projectWith(P, shaft);
  return t;
}

RoadmapError roadmapError(const ProjectedTool& e, const ProjectedTool& t, const Vec2& s) {
  RoadmapError r;
  r.signedTipMm = (e.tip - t.tip).cwiseProduct(s);
  r.tipDistanceMm = r.signedTipMm.norm();
  const Vec2 de = (e.tip - e.shaft).cwiseProduct(s), dt = (t.tip - t.shaft).cwiseProduct(s);
  const double c = de.dot(dt) / std::max(1e-12, de.norm() * dt.norm());
  r.angleDeg = std::acos(std::clamp(c, -1.0, 1.0)) * 180.0 / M_PI;
  return r;
}

cv::Mat drawRoadmap(const cv::Mat& L, const ProjectedTool& tool) {
  cv::Mat out;
  cv::cvtColor(windowForDisplay(L), out, cv::COLOR_GRAY2BGR);
  if (tool.inFront) {
    const cv::Point tip(int(std::lround(tool.tip.x())), int(std::lround(tool.tip.y())));
    const cv::Point shaft(int(std::lround(tool.shaft.x())), int(std::lround(tool.shaft.y())));
    cv::line(out, shaft, tip, cv::Scalar(0, 200, 255), 3, cv::LINE_AA);
    cv::circle(out, tip, 8, cv::Scalar(0, 255, 0), 2, cv::LINE_AA);
  }
  return out;
}

} // namespace mtfn
