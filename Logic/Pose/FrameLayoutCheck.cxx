#include "Pose/FrameLayoutCheck.h"

#include "Core/Error.h"
#include "Core/Parallel.h"
#include "Geometry/CArmPose.h"
#include "Pose/FiducialMatcher.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

namespace mtfn {

namespace {

constexpr double kDeg = M_PI / 180;

std::string fixed(double x, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << x;
  return s.str();
}

std::string angles(const FrameCheckView& v) {
  auto one = [](double a, const char* pos, const char* neg) {
    return std::string(a >= 0 ? pos : neg) + " " + fixed(std::abs(a), 0);
  };
  return one(v.primaryDeg, "LAO", "RAO") + " / " + one(v.secondaryDeg, "CRA", "CAU");
}

/// T_FG^Source of a view: the C-arm turned by the angles about the frame's centre, the
/// nominal set-up's axes (the frame under the table, the source below it).
Mat4 viewPose(double primaryDeg, double secondaryDeg, const Vec3& centreFG, double distance) {
  const Mat4 fgToTable = fgToLPSNominal(Vec3::Zero());
  const Vec3 centre = transformPoint(fgToTable, centreFG);
  return invertRigid(sourceToLPSFromAngles(primaryDeg * kDeg, secondaryDeg * kDeg, distance, centre)) * fgToTable;
}

/// Which labels the matcher gives each detection (fiducial index or -1).
bool isTruth(const FiducialMatch& m, const std::vector<int>& truth) {
  if (m.size() == 0) return false;
  for (size_t n = 0; n < m.size(); ++n)
    if (truth[m.detection[n]] != m.fiducial[n]) return false;
  return true;
}

FrameCheckView checkView(const FrameDefinition& frame, const FrameCheckOptions& o, double a, double b,
                         const Vec3& centre) {
  FrameCheckView v;
  v.primaryDeg = a;
  v.secondaryDeg = b;
  const CArmCamera& cam = o.camera;
  const Mat4 T = viewPose(a, b, centre, o.sourceToFrameMm);
  const double f = 0.5 * (cam.focalLengthPx().x() + cam.focalLengthPx().y());
  const auto& F = frame.fiducials;
  std::vector<Vec2> uv(F.size());
  std::vector<double> d(F.size());
  for (size_t i = 0; i < F.size(); ++i) {
    const Vec3 x = transformPoint(T, F[i].center);
    uv[i] = cam.project(x);
    d[i] = F[i].diameter * f / x.z();
  }
  // What a detector reports: every blob that touches no other (merged blobs are dropped).
  v.separationPx = std::numeric_limits<double>::infinity();
  std::vector<FiducialDetection> dets;
  std::vector<int> truth;
  for (size_t i = 0; i < F.size(); ++i) {
    bool alone = true;
    for (size_t j = 0; j < F.size(); ++j) {
      if (j == i) continue;
      const double gap = (uv[i] - uv[j]).norm() - 0.5 * (d[i] + d[j]);
      v.separationPx = std::min(v.separationPx, gap);
      if (gap < 0) alone = false;
    }
    if (!alone) continue;
    FiducialDetection det;
    det.uv = uv[i];
    det.diameterPx = d[i];
    dets.push_back(det);
    truth.push_back(int(i));
  }
  v.inView = int(dets.size());
  // How badly a wrong pose explains the blobs: RMS of each blob's distance to the pose's
  // nearest predicted sphere, capped at a blob diameter; and its share of them.
  auto offer = [&](size_t pairs, const Mat4& wrong, const std::vector<FiducialDetection>& seen, bool mirrored) {
    if (pairs < size_t(o.minPairs) || dets.empty()) return;
    std::vector<Vec2> pred;
    for (const Fiducial& fid : F) {
      const Vec3 x = transformPoint(wrong, fid.center);
      if (x.z() > fid.diameter) pred.push_back(cam.project(x));
    }
    double sq = 0;
    for (const auto& e : seen) {
      double nearest = e.diameterPx;
      for (const Vec2& p : pred) nearest = std::min(nearest, (p - e.uv).norm());
      sq += nearest * nearest;
    }
    const double margin = std::sqrt(sq / seen.size());
    v.wrongShare = std::max(v.wrongShare, double(pairs) / seen.size());
    if (margin < v.marginPx) {
      v.marginPx = margin;
      v.wrongPairs = pairs;
      v.wrongIsMirrored = mirrored;
    }
  };
  FiducialMatchOptions mo;
  mo.threads = 1;
  mo.searchMirrored = false;
  mo.exploreAlternatives = true;
  mo.minPairs = o.minPairs;
  const FiducialMatch m = matchFiducialsWithoutPrior(dets, frame, cam, mo);
  v.trueLabelling = isTruth(m, truth);
  v.matched = m.size() > 0 || !m.refusal.empty();
  v.wrongAccepted = m.size() > 0 && !v.trueLabelling;
  if (!v.trueLabelling) offer(m.size(), m.FGToSource, dets, false); // the matcher itself was fooled
  offer(m.alternativePairs, m.alternativeFGToSource, dets, false);
  // The mirrored image: any labelling of it is wrong.
  std::vector<FiducialDetection> flipped = dets;
  for (auto& e : flipped) e.uv.x() = cam.width() - 1 - e.uv.x();
  mo.exploreAlternatives = false;
  const FiducialMatch mm = matchFiducialsWithoutPrior(flipped, frame, cam, mo);
  offer(mm.size(), mm.FGToSource, flipped, true);
  offer(mm.alternativePairs, mm.alternativeFGToSource, flipped, true);
  return v;
}

} // namespace

FrameCheckReport checkFrameLayout(const FrameDefinition& frame, const FrameCheckOptions& o) {
  if (static_cast<int>(frame.fiducials.size()) < o.minPairs)
    throw InputError("frame check: the frame has " + std::to_string(frame.fiducials.size()) + " fiducials; at least " +
                     std::to_string(o.minPairs) + " are needed for a pose");
  if (!(o.maxAngleDeg >= 0) || !(o.stepDeg > 0) || !(o.sourceToFrameMm > 0) || o.sourceToFrameMm >= o.camera.sid())
    throw InputError("frame check: need angles >= 0, a step > 0 and 0 < source-to-frame distance < SID");
  FrameCheckReport r;
  std::vector<Vec3> X;
  Vec3 centre = Vec3::Zero();
  for (const Fiducial& fid : frame.fiducials) {
    X.push_back(fid.center);
    centre += fid.center;
  }
  centre /= double(X.size());
  r.flatness = flatness(X);
  r.planes = fiducialPlanes(frame);

  std::vector<std::pair<double, double>> grid;
  const int n = int(std::floor(o.maxAngleDeg / o.stepDeg + 1e-9));
  for (int i = -n; i <= n; ++i)
    for (int j = -n; j <= n; ++j) grid.push_back({i * o.stepDeg, j * o.stepDeg});
  r.views.resize(grid.size());
  if (!r.planes.empty())
    parallelFor(
        long(grid.size()), o.threads,
        [&](long b, long e) {
          for (long k = b; k < e; ++k) r.views[k] = checkView(frame, o, grid[k].first, grid[k].second, centre);
        },
        1);
  for (size_t k = 0; k < r.views.size(); ++k) {
    const FrameCheckView& v = r.views[k];
    if (v.separationPx < 0) ++r.viewsWithOverlap;
    if (r.worst < 0 || v.marginPx < r.views[r.worst].marginPx) r.worst = int(k);
    if (r.closest < 0 || v.separationPx < r.views[r.closest].separationPx) r.closest = int(k);
  }

  if (r.flatness < o.minFlatness)
    r.problems.push_back("too flat: thickness / extent " + fixed(r.flatness, 3) + " < " + fixed(o.minFlatness, 2) +
                         " (the DLT and the depth need spheres well off one plane; widen the layer gap)");
  if (r.planes.empty()) {
    r.problems.push_back(
        "no plane facing the beam holds 4 or more spheres: the prior-free matcher seeds its "
        "hypotheses within such a plane");
    return r;
  }
  const FrameCheckView* share = nullptr;
  for (const FrameCheckView& v : r.views) {
    if (v.inView < o.minPairs) continue; // nothing to match; not the layout's fault
    if (!v.trueLabelling && !v.wrongAccepted) ++r.viewsUnmatched;
    if (!share || v.wrongShare > share->wrongShare) share = &v;
    if (v.wrongAccepted && r.problems.empty())
      r.problems.push_back("confusable: at " + angles(v) + " the prior-free matcher returns a wrong labelling");
  }
  const FrameCheckView& w = r.views[r.worst];
  if (w.marginPx < o.minMarginPx)
    r.problems.push_back(std::string("confusable: at ") + angles(w) + " a wrong labelling of " +
                         std::to_string(w.wrongPairs) + " spheres" +
                         (w.wrongIsMirrored ? " (of the mirrored image)" : "") + " explains the blobs to " +
                         fixed(w.marginPx, 2) + " px RMS (needs >= " + fixed(o.minMarginPx, 1) + " px at SID " +
                         fixed(o.camera.sid(), 0) + " mm): a symmetric or near-symmetric layout");
  if (share && share->wrongShare >= o.maxWrongShare)
    r.problems.push_back("confusable: at " + angles(*share) + " a wrong labelling explains " +
                         fixed(100 * share->wrongShare, 0) + "% of the " + std::to_string(share->inView) +
                         " blobs (at most " + fixed(100 * o.maxWrongShare, 0) + "%): a periodic layout");
  if (r.viewsUnmatched > 0)
    r.notes.push_back("no labelling without a prior (refused or none found) in " + std::to_string(r.viewsUnmatched) +
                      " of " + std::to_string(r.views.size()) +
                      " views (the most oblique): there the pose needs a prior");
  const FrameCheckView& ap = *std::min_element(r.views.begin(), r.views.end(), [](const auto& x, const auto& y) {
    return std::hypot(x.primaryDeg, x.secondaryDeg) < std::hypot(y.primaryDeg, y.secondaryDeg);
  });
  if (ap.separationPx < 0)
    r.problems.push_back("blobs overlap even at " + angles(ap) + " (" + fixed(ap.separationPx, 1) +
                         " px): spread the spheres of different planes further apart in (x, y)");
  return r;
}

} // namespace mtfn
