// Matching on layouts other than the bundled one (Docs/Pose.md "Matching"): random
// two- and three-plane layouts from the generator, partial visibility, mirrored images,
// and the refusals (fewer than six, a flat set, an ambiguous symmetric layout). Oracle:
// the synthetic truth labels; a refusal is never a wrong label.
#include "Pose/FiducialMatcher.h"
#include "Pose/FrameLayoutGenerator.h"
#include "Pose/FramePlanes.h"
#include "Pose/MatchReport.h"
#include "TestPoseSupport.h"

#include <gtest/gtest.h>

#include <iostream>

using namespace mtfn;

namespace {

struct Tally {
  int correct = 0, wrong = 0, genuine = 0, refused = 0, views = 0;
};

void score(const FiducialMatch& m, const test::SyntheticDetections& s, const FrameDefinition& f, Tally& t) {
  ++t.views;
  for (int id : s.truthId) t.genuine += id >= 0;
  if (!m.refusal.empty() || m.mirrored) ++t.refused;
  for (size_t n = 0; n < m.size(); ++n)
    (s.truthId[m.detection[n]] == f.fiducials[m.fiducial[n]].id ? t.correct : t.wrong)++;
}

FrameDefinition layoutWith(const std::vector<Vec3>& centres) {
  FrameDefinition f;
  for (size_t i = 0; i < centres.size(); ++i) {
    Fiducial fid;
    fid.id = int(i) + 1;
    fid.center = centres[i];
    fid.layer = centres[i].z() > 20 ? Fiducial::Layer::Top : Fiducial::Layer::Bottom;
    f.fiducials.push_back(fid);
  }
  return f;
}

/// A layout with a 180-degree symmetry about the z axis: each sphere has a twin at (-x, -y).
FrameDefinition symmetricLayout() {
  std::vector<Vec3> c;
  for (const Vec3& p :
       {Vec3(9.2, 14.8, 0), Vec3(-11, -18.3, 0), Vec3(20.4, -9.1, 0), Vec3(3, 24, 0), Vec3(24.5, 10, 0)}) {
    c.push_back(p);
    c.push_back(Vec3(-p.x(), -p.y(), 0));
  }
  for (const Vec3& p : {Vec3(-4.5, -23.9, 40), Vec3(0.7, 14.4, 40), Vec3(17, 2, 40), Vec3(-20, 15, 40)}) {
    c.push_back(p);
    c.push_back(Vec3(-p.x(), -p.y(), 40));
  }
  return layoutWith(c);
}

} // namespace

TEST(FramePlanes, FindsTheTwoLayersOfTheBundledFrame) {
  const FrameDefinition f = test::bundledFrame();
  const auto planes = fiducialPlanes(f);
  ASSERT_EQ(planes.size(), 2u);
  EXPECT_EQ(planes[0].members.size(), 10u); // bottom (10) first: most populated
  EXPECT_EQ(planes[1].members.size(), 9u);
  for (const auto& p : planes) {
    EXPECT_EQ(p.normal, Vec3::UnitZ());
    for (int m : p.members) {
      EXPECT_EQ(f.fiducials[m].layer, f.fiducials[p.members[0]].layer);
      EXPECT_EQ(p.coordinates(f.fiducials[m].center), f.fiducials[m].center.head<2>()); // bit for bit
    }
  }
  EXPECT_GT(flatness([&] {
              std::vector<Vec3> X;
              for (const auto& fid : f.fiducials) X.push_back(fid.center);
              return X;
            }()),
            0.3);
}

TEST(FramePlanes, FindsThreePlanesAndATiltedOne) {
  std::vector<Vec3> c;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> U(-25, 25);
  for (double z : {0.0, 20.0, 40.0})
    for (int k = 0; k < 5; ++k) c.push_back(Vec3(U(rng), U(rng), z));
  // A fourth plane tilted by 30 degrees about x, shifted up out of the others' way.
  const Mat3 R = Eigen::AngleAxisd(30 * M_PI / 180, Vec3::UnitX()).toRotationMatrix();
  for (int k = 0; k < 4; ++k) c.push_back(R * Vec3(U(rng), U(rng), 0) + Vec3(0, 0, 80));
  const FrameDefinition f = layoutWith(c);
  const auto planes = fiducialPlanes(f);
  ASSERT_EQ(planes.size(), 4u);
  int tilted = 0;
  for (const auto& p : planes) {
    EXPECT_LT(p.thicknessMm, 1e-9);
    EXPECT_NEAR(p.e1.cross(p.e2).dot(p.normal), 1.0, 1e-12);
    if (std::abs(p.normal.dot(R.col(2)) - 1) < 1e-9) ++tilted;
  }
  EXPECT_EQ(tilted, 1);
}

// 30 random layouts (two planes 10 + 9, two planes 7 + 7, three planes 6 + 6 + 6), 20 views
// each within +-20 deg, 0.3 px noise, 2 dropped, 2 spurious: no wrong label, and every sphere
// labelled where a plane shows 4 of its spheres (what the prior-free search seeds from).
TEST(Matching, RandomLayoutsAllLabelsCorrectWithoutPrior) {
  std::mt19937_64 rng(21);
  const CArmCamera cam = test::paperCamera();
  const FrameDefinition like = test::bundledFrame();
  Tally t, unseedable;
  for (int layout = 0; layout < 30; ++layout) {
    FrameLayoutSpec spec;
    if (layout % 3 == 1) spec.counts = {7, 7};
    if (layout % 3 == 2) {
      spec.counts = {6, 6, 6};
      spec.planeZ = {0, 20, 40};
      spec.minCrossSpacing = 7;
    }
    const FrameDefinition f = randomFrameLayout(spec, like, rng());
    const auto planes = fiducialPlanes(f);
    for (int v = 0; v < 20; ++v) {
      const auto s = test::syntheticDetections(rng, f, cam, test::randomView(rng), 0.3, 2, 2);
      const FiducialMatch m = matchFiducialsWithoutPrior(s.detections, f, cam);
      // The prior-free search seeds its hypotheses in one plane: it needs 4 of a plane.
      size_t seedable = 0;
      for (const auto& p : planes) {
        size_t n = 0;
        for (int id : s.truthId)
          for (int k : p.members) n += f.fiducials[k].id == id;
        seedable = std::max(seedable, n);
      }
      Tally& into = seedable >= 4 ? t : unseedable;
      const int before = into.correct;
      score(m, s, f, into);
      if (into.correct - before != int(s.detections.size()) - 2)
        std::cout << "layout " << layout << " view " << v << ": " << into.correct - before << " correct of "
                  << s.detections.size() - 2 << ", at most " << seedable << " of a plane"
                  << (m.refusal.empty() ? "" : ", refused: " + m.refusal) << "\n";
    }
  }
  std::cout << t.views << " views: " << t.correct << " of " << t.genuine << " labelled, " << t.wrong << " wrong, "
            << t.refused << " refused; " << unseedable.views
            << " views with < 4 spheres of any plane: " << unseedable.correct << " of " << unseedable.genuine
            << " labelled, " << unseedable.wrong << " wrong\n";
  EXPECT_EQ(t.wrong + unseedable.wrong, 0);
  EXPECT_EQ(t.refused, 0);
  EXPECT_EQ(t.correct, t.genuine);
}

// The frame partly outside the image (isocentre shifted up to 90 mm): whatever is in view
// is labelled right or the view is refused; never a wrong label.
TEST(Matching, PartialVisibilityNeverGivesAWrongLabel) {
  std::mt19937_64 rng(22);
  const CArmCamera cam = test::paperCamera();
  const FrameDefinition like = test::bundledFrame();
  Tally t;
  int posed = 0;
  for (int layout = 0; layout < 10; ++layout) {
    const FrameDefinition f = layout == 0 ? like : randomFrameLayout({}, like, rng());
    for (int v = 0; v < 20; ++v) {
      const auto s = test::syntheticDetections(rng, f, cam, test::randomView(rng, 20, 90), 0.3, 1, 2);
      const FiducialMatch m = matchFiducialsWithoutPrior(s.detections, f, cam);
      score(m, s, f, t);
      posed += m.size() > 0;
      if (m.size()) { EXPECT_GE(m.size(), 6u); }
    }
  }
  std::cout << t.views << " views, " << posed << " posed, " << t.refused << " refused; " << t.correct << " of "
            << t.genuine << " labelled, " << t.wrong << " wrong\n";
  EXPECT_EQ(t.wrong, 0);
  EXPECT_GT(posed, t.views / 2);
}

TEST(Matching, MirroredImagesOfRandomLayoutsAreReported) {
  std::mt19937_64 rng(23);
  const CArmCamera cam = test::paperCamera();
  int mirrored = 0, wrong = 0, total = 0;
  for (int layout = 0; layout < 10; ++layout) {
    const FrameDefinition f = randomFrameLayout({}, test::bundledFrame(), rng());
    for (int v = 0; v < 3; ++v) {
      auto s = test::syntheticDetections(rng, f, cam, test::randomView(rng), 0.3, 0, 1);
      for (auto& d : s.detections) d.uv.x() = cam.width() - 1 - d.uv.x();
      const FiducialMatch m = matchFiducialsWithoutPrior(s.detections, f, cam);
      ++total;
      mirrored += m.mirrored;
      wrong += m.size() > 0; // any label of a mirrored image is wrong
    }
  }
  EXPECT_EQ(wrong, 0);
  EXPECT_EQ(mirrored, total);
}

TEST(Matching, FewerThanSixOrAFlatSetIsRefusedWithTheReason) {
  std::mt19937_64 rng(24);
  const FrameDefinition f = test::bundledFrame();
  const CArmCamera cam = test::paperCamera();
  const Mat4 T = test::randomView(rng, 10, 10);
  // Only the bottom layer: a plane.
  FrameDefinition bottom = f;
  bottom.fiducials.erase(std::remove_if(bottom.fiducials.begin(), bottom.fiducials.end(),
                                        [](const Fiducial& x) { return x.layer == Fiducial::Layer::Top; }),
                         bottom.fiducials.end());
  const auto flat = test::syntheticDetections(rng, bottom, cam, T, 0.3, 0, 0);
  const FiducialMatch m = matchFiducialsWithoutPrior(flat.detections, f, cam);
  EXPECT_EQ(m.size(), 0u);
  EXPECT_NE(m.refusal.find("one plane"), std::string::npos) << m.refusal;
  // Five spheres of both layers.
  FrameDefinition five = f;
  five.fiducials = {f.fiducials[0], f.fiducials[3], f.fiducials[6], f.fiducials[12], f.fiducials[15]};
  const auto few = test::syntheticDetections(rng, five, cam, T, 0.3, 0, 0);
  const FiducialMatch m5 = matchFiducialsWithoutPrior(few.detections, f, cam);
  EXPECT_EQ(m5.size(), 0u);
  EXPECT_NE(m5.refusal.find("at least 6 needed"), std::string::npos) << m5.refusal;
  // Through the prior path too.
  const FiducialMatch p5 = matchFiducials(few.detections, f, cam, T);
  EXPECT_EQ(p5.size(), 0u);
  EXPECT_FALSE(p5.refusal.empty());
}

// A layout with a 180-degree symmetry: two poses give the same image, so no labelling can
// be trusted; the matcher refuses instead of picking one.
TEST(Matching, SymmetricLayoutIsRefusedAsAmbiguous) {
  std::mt19937_64 rng(25);
  const FrameDefinition f = symmetricLayout();
  const CArmCamera cam = test::paperCamera();
  for (int v = 0; v < 10; ++v) {
    const auto s = test::syntheticDetections(rng, f, cam, test::randomView(rng), 0.3, 0, 0);
    const FiducialMatch m = matchFiducialsWithoutPrior(s.detections, f, cam);
    EXPECT_EQ(m.size(), 0u);
    EXPECT_NE(m.refusal.find("ambiguous"), std::string::npos) << m.refusal;
  }
}

// The per-view report names each rejected blob's reason: spurious blobs far from any sphere
// are "gate", a blob at a missing sphere's place but half its size is "size"; the counts
// add up and the expected count is the truth's in-image count.
TEST(MatchReport, CountsAndReasonsAgreeWithTheTruth) {
  std::mt19937_64 rng(26);
  const FrameDefinition f = test::bundledFrame();
  const CArmCamera cam = test::paperCamera();
  const Mat4 T = test::randomView(rng, 10, 10);
  auto s = test::syntheticDetections(rng, f, cam, T, 0.3, 1, 3);
  // The dropped sphere: the one in view whose id is absent; put a half-size blob there.
  int missing = -1;
  const double focal = cam.focalLengthPx().x();
  auto blob = [&](const Fiducial& x) { return x.diameter * focal / transformPoint(T, x.center).z(); };
  for (const Fiducial& fid : f.fiducials) {
    if (std::find(s.truthId.begin(), s.truthId.end(), fid.id) != s.truthId.end()) continue;
    bool overlaps = false; // spheres whose blobs merge are not detected, and not expected
    for (const Fiducial& o : f.fiducials)
      if (o.id != fid.id &&
          (cam.project(T, o.center) - cam.project(T, fid.center)).norm() < 0.5 * (blob(o) + blob(fid)))
        overlaps = true;
    if (!overlaps) missing = fid.id;
  }
  ASSERT_GE(missing, 0);
  const Fiducial& mf =
      *std::find_if(f.fiducials.begin(), f.fiducials.end(), [&](const Fiducial& x) { return x.id == missing; });
  FiducialDetection half;
  half.uv = cam.project(T, mf.center);
  half.diameterPx = 0.5 * blob(mf);
  s.detections.push_back(half);
  s.truthId.push_back(-1);
  const FiducialMatch m = matchFiducialsWithoutPrior(s.detections, f, cam);
  const FiducialMatchReport r = reportMatch(s.detections, f, cam, m);
  std::cout << r.summary() << "\n";
  EXPECT_EQ(r.detected, int(s.detections.size()));
  EXPECT_EQ(r.matched, int(s.detections.size()) - 4);
  EXPECT_EQ(r.expectedInView, r.matched + 1);
  EXPECT_EQ(r.count(FiducialMatchReport::Rejection::Gate), 3);
  EXPECT_EQ(r.count(FiducialMatchReport::Rejection::Size), 1);
  ASSERT_EQ(r.missedIds.size(), 1u);
  EXPECT_EQ(r.missedIds[0], missing);
  // A refused view: every blob "no pose", with the reason.
  const FiducialMatch none = matchFiducialsWithoutPrior({s.detections.begin(), s.detections.begin() + 4}, f, cam);
  const FiducialMatchReport rn = reportMatch({s.detections.begin(), s.detections.begin() + 4}, f, cam, none);
  EXPECT_EQ(rn.count(FiducialMatchReport::Rejection::NoPose), 4);
  EXPECT_EQ(rn.expectedInView, -1);
}
