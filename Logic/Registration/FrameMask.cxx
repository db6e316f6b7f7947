#include "Registration/FrameMask.h"

#include "Core/Error.h"

#include <opencv2/imgproc.hpp>

#include <array>
#include <cmath>
#include <vector>

namespace mtfn {
namespace {

constexpr int kShift = 4; // cv drawing with 1/16 px sub-pixel coordinates

cv::Point toPoint(const Vec2& uv) {
  return {int(std::lround(uv.x() * (1 << kShift))), int(std::lround(uv.y() * (1 << kShift)))};
}

/// Mask out a 3D segment (FG, mm) projected through the camera as a line of `widthPx`.
void maskSegment(cv::Mat& mask, const CArmCamera& cam, const Mat4& FGToSource, const Vec3& a, const Vec3& b,
                 double widthPx) {
  const Vec3 pa = transformPoint(FGToSource, a), pb = transformPoint(FGToSource, b);
  if (!(pa.z() > 0) || !(pb.z() > 0)) return;
  cv::line(mask, toPoint(cam.project(pa)), toPoint(cam.project(pb)), cv::Scalar(0),
           std::max(1, int(std::ceil(widthPx))), cv::LINE_8, kShift);
}

} // namespace

cv::Mat frameMask(const FrameDefinition& frame, const CArmCamera& cam, const Mat4& FGToSource,
                  const FrameMaskOptions& o) {
  const std::string why = rigidTransformProblem(FGToSource, 1e-6);
  if (!why.empty()) throw InputError("frame mask: T_FG^Source is not rigid: " + why);
  cv::Mat mask(cam.height(), cam.width(), CV_8UC1, cv::Scalar(255));
  const double px = std::min(cam.pixelSpacing().x(), cam.pixelSpacing().y());
  auto mmToPx = [&](double mm, double z) { return mm * cam.sid() / z / px; };

  if (o.fiducials)
    for (const Fiducial& f : frame.fiducials) {
      const Vec3 p = transformPoint(FGToSource, f.center);
      if (!(p.z() > 0)) continue;
      const double r = 0.5 * mmToPx(f.diameter, p.z()) + o.marginPx;
      cv::circle(mask, toPoint(cam.project(p)), int(std::lround(r * (1 << kShift))), cv::Scalar(0), cv::FILLED,
                 cv::LINE_8, kShift);
    }

  for (const FrameDefinition::Plate& plate : frame.plates) {
    const double z = transformPoint(FGToSource, plate.center).z();
    if (!(z > 0)) continue;
    if (o.plateEdges) {
      // A plate's chord is smooth where rays cross both large faces and changes fast where
      // they leave through a side face: mask the projections of the four side faces (the
      // plates are slabs in the FG x-y plane) and their edges, widened by the margin.
      const Vec3 h = plate.size / 2;
      std::array<Vec3, 8> c;
      for (int i = 0; i < 8; ++i)
        c[std::size_t(i)] =
            plate.center + Vec3((i & 1) ? h.x() : -h.x(), (i & 2) ? h.y() : -h.y(), (i & 4) ? h.z() : -h.z());
      for (int axis : {1, 2}) // side faces: x = +-h.x (bit 1) and y = +-h.y (bit 2)
        for (int side : {0, axis}) {
          std::vector<cv::Point> quad;
          bool visible = true;
          const int other = 3 - axis;
          for (int k : {0, other, other | 4, 4}) {
            const Vec3 p = transformPoint(FGToSource, c[std::size_t(side | k)]);
            visible = visible && p.z() > 0;
            quad.push_back(toPoint(cam.project(p)));
          }
          if (!visible) continue;
          cv::fillConvexPoly(mask, quad, cv::Scalar(0), cv::LINE_8, kShift);
          for (std::size_t e = 0; e < 4; ++e)
            cv::line(mask, quad[e], quad[(e + 1) % 4], cv::Scalar(0), int(std::ceil(2 * o.marginPx + 1)), cv::LINE_8,
                     kShift);
        }
    }
    if (o.coils && plate.material == "fg")
      for (double half : coilLoopHalfSizes(plate)) {
        const Vec3 c = plate.center;
        const std::array<Vec3, 4> q = {c + Vec3(-half, -half, 0), c + Vec3(half, -half, 0), c + Vec3(half, half, 0),
                                       c + Vec3(-half, half, 0)};
        for (int i = 0; i < 4; ++i)
          maskSegment(mask, cam, FGToSource, q[std::size_t(i)], q[std::size_t((i + 1) % 4)],
                      mmToPx(o.coilWidthMm, z) + 2 * o.marginPx);
      }
  }
  return mask;
}

} // namespace mtfn
