// The frame-layout check (Docs/FrameDesign.md "Checking a layout"): the bundled frame and
// generated layouts pass; symmetric, periodic and flat layouts are refused with the reason.
// Oracles: layouts whose confusion is known by construction (a 180-degree twin, a grid
// shifted by one period, two planes 2 mm apart).
#include "Core/Error.h"
#include "Pose/FrameLayoutCheck.h"
#include "Pose/FrameLayoutGenerator.h"
#include "TestPoseSupport.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

using namespace mtfn;

namespace {

FrameDefinition layoutWith(const std::vector<Vec3>& centres) {
  FrameDefinition f;
  for (size_t i = 0; i < centres.size(); ++i) {
    Fiducial fid;
    fid.id = int(i) + 1;
    fid.center = centres[i];
    fid.layer = centres[i].z() > 1 ? Fiducial::Layer::Top : Fiducial::Layer::Bottom;
    f.fiducials.push_back(fid);
  }
  return f;
}

bool mentions(const FrameCheckReport& r, const std::string& what) {
  for (const auto& p : r.problems)
    if (p.find(what) != std::string::npos) return true;
  return false;
}

void print(const std::string& name, const FrameCheckReport& r) {
  const FrameCheckView& w = r.views[r.worst];
  std::cout << name << ": worst margin " << w.marginPx << " px (" << w.wrongPairs << " spheres) at " << w.primaryDeg
            << "/" << w.secondaryDeg << ", smallest separation " << r.views[r.closest].separationPx << " px, flatness "
            << r.flatness << ", " << r.planes.size() << " planes; " << (r.ok() ? "ok" : r.problems.front()) << "\n";
}

FrameCheckOptions quick() {
  FrameCheckOptions o;
  o.stepDeg = 20; // 25 views: enough to meet each layout's confusion
  return o;
}

} // namespace

TEST(FrameCheck, BundledFramePasses) {
  const FrameCheckReport r = checkFrameLayout(test::bundledFrame());
  print("bundled", r);
  EXPECT_TRUE(r.ok());
  EXPECT_EQ(r.views.size(), 81u); // +-40 deg in 10 deg steps, both angles
  EXPECT_GE(r.views[r.worst].marginPx, 3.0);
  EXPECT_EQ(r.planes.size(), 2u);
  // The truth at every view within +-30 deg (the most oblique corners may be refused), and
  // never a wrong labelling.
  for (const auto& v : r.views) {
    EXPECT_FALSE(v.wrongAccepted);
    if (std::max(std::abs(v.primaryDeg), std::abs(v.secondaryDeg)) <= 30) {
      EXPECT_TRUE(v.trueLabelling || v.inView < 6) << v.primaryDeg << "/" << v.secondaryDeg;
    }
  }
}

TEST(FrameCheck, SymmetricLayoutIsRefused) {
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
  const FrameCheckReport r = checkFrameLayout(layoutWith(c), quick());
  print("symmetric", r);
  EXPECT_FALSE(r.ok());
  EXPECT_TRUE(mentions(r, "confusable"));
  EXPECT_LT(r.views[r.worst].marginPx, 0.5);
}

TEST(FrameCheck, PeriodicGridIsRefused) {
  std::vector<Vec3> c;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 3; ++j) c.push_back(Vec3(-21 + 14 * i, -14 + 14 * j, 0));
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) c.push_back(Vec3(-14 + 14 * i + 7, -14 + 14 * j + 7, 40));
  const FrameCheckReport r = checkFrameLayout(layoutWith(c), quick());
  print("grid", r);
  EXPECT_FALSE(r.ok());
  EXPECT_TRUE(mentions(r, "confusable"));
}

TEST(FrameCheck, FlatLayoutIsRefused) {
  FrameDefinition f = test::bundledFrame();
  for (auto& fid : f.fiducials)
    if (fid.layer == Fiducial::Layer::Top) fid.center.z() = 2; // a 2 mm "gap"
  const FrameCheckReport r = checkFrameLayout(f, quick());
  print("flat", r);
  EXPECT_TRUE(mentions(r, "too flat"));
  EXPECT_THROW(checkFrameLayout(layoutWith({Vec3(0, 0, 0), Vec3(10, 0, 0)})), InputError);
}

TEST(FrameCheck, GeneratedLayoutPassesAndIsIrregular) {
  FrameCheckReport r;
  const FrameDefinition f = proposeFrameLayout({}, test::bundledFrame(), 7, quick(), r);
  print("generated", r);
  EXPECT_TRUE(r.ok());
  ASSERT_EQ(f.fiducials.size(), 19u);
  EXPECT_EQ(f.plates.size(), test::bundledFrame().plates.size()); // plates copied from the template
  for (size_t i = 0; i < f.fiducials.size(); ++i)
    for (size_t j = i + 1; j < f.fiducials.size(); ++j) {
      const double dxy = (f.fiducials[i].center - f.fiducials[j].center).head<2>().norm();
      EXPECT_GE(dxy, f.fiducials[i].center.z() == f.fiducials[j].center.z() ? 13.0 : 8.0);
    }
  // Same seed, same layout.
  FrameCheckReport again;
  const FrameDefinition g = proposeFrameLayout({}, test::bundledFrame(), 7, quick(), again);
  for (size_t i = 0; i < f.fiducials.size(); ++i) EXPECT_EQ(f.fiducials[i].center, g.fiducials[i].center);
  FrameLayoutSpec impossible;
  impossible.counts = {60, 9};
  EXPECT_THROW(randomFrameLayout(impossible, test::bundledFrame(), 1), InputError);
}
