// The frame mask against an independent oracle: the simulator's analytic line integrals
// of each part of the frame (FrameProjector). Wherever a part puts something into the
// image that the patient CT lacks, the mask must leave it out, and it must not take much more.
#include "Core/Error.h"
#include "IO/CaseIO.h"
#include "Registration/FrameMask.h"
#include "Simulation/CaseScenario.h"
#include "Simulation/FrameProjector.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

using namespace mtfn;

namespace {

FrameDefinition bundledFrame() { return readFrame(MTFN_SOURCE_DIR "/Resources/Frames/MountingFrame19.frame.json"); }

/// Pixels where the part's line integral is present (fiducials, coils) or jumps (plate edges).
cv::Mat partFootprint(const cv::Mat& L, bool edgesOnly) {
  if (!edgesOnly) return L > 1e-6;
  cv::Mat gx, gy;
  cv::Sobel(L, gx, CV_32F, 1, 0, 1);
  cv::Sobel(L, gy, CV_32F, 0, 1, 1);
  return (cv::abs(gx) > 0.05f) | (cv::abs(gy) > 0.05f); // a plate is >= 1 mm of HU >= 0
}

TEST(RegistrationFrameMask, CoversEveryPartTheSimulatorDraws) {
  const FrameDefinition frame = bundledFrame();
  ASSERT_FALSE(frame.plates.empty());
  const CArmCamera cam(400, 400, 1000, Vec2(0.75, 0.75));
  for (double primary : {0.0, 25.0}) {
    CaseScenario s;
    s.primaryDeg = primary;
    s.secondaryDeg = -10;
    const Mat4 FGToSource = makeCasePoses(s, Vec3(0, 0, 0)).FGToSource;
    const cv::Mat mask = frameMask(frame, cam, FGToSource);
    ASSERT_EQ(mask.type(), CV_8UC1);
    ASSERT_EQ(mask.size(), cv::Size(400, 400));

    struct Part {
      const char* name;
      bool fiducials, coils, plates, edgesOnly;
    };
    for (const Part& p : {Part{"fiducials", true, false, false, false}, Part{"coils", false, true, false, false},
                          Part{"plate edges", false, false, true, true}}) {
      FrameMaterials m;
      m.fiducials = p.fiducials;
      m.coils = p.coils;
      m.plates = p.plates;
      const cv::Mat drawn = partFootprint(frameLineIntegral(frame, cam, FGToSource, m), p.edgesOnly);
      ASSERT_GT(cv::countNonZero(drawn), 20) << p.name;
      const int uncovered = cv::countNonZero(drawn & (mask != 0));
      EXPECT_EQ(uncovered, 0) << p.name << " at primary " << primary;

      // That part alone is masked by its own option, and the others leave it.
      FrameMaskOptions only;
      only.fiducials = p.fiducials;
      only.coils = p.coils;
      only.plateEdges = p.plates;
      EXPECT_EQ(cv::countNonZero(drawn & (frameMask(frame, cam, FGToSource, only) != 0)), 0) << p.name;
    }
    // Not much more than that: the masked area stays a modest part of the view.
    const double masked = 1.0 - cv::countNonZero(mask) / double(mask.total());
    EXPECT_GT(masked, 0.02);
    EXPECT_LT(masked, 0.35) << "primary " << primary;
  }
}

TEST(RegistrationFrameMask, OptionsAndBadInput) {
  const FrameDefinition frame = bundledFrame();
  const CArmCamera cam(200, 150, 1000, Vec2(1.5, 1.5));
  const Mat4 FGToSource = makeCasePoses(CaseScenario{}, Vec3(0, 0, 0)).FGToSource;
  FrameMaskOptions none;
  none.fiducials = none.coils = none.plateEdges = false;
  const cv::Mat all = frameMask(frame, cam, FGToSource, none);
  EXPECT_EQ(cv::countNonZero(all), 200 * 150);
  // A larger margin masks more.
  FrameMaskOptions wide;
  wide.marginPx = 5;
  EXPECT_LT(cv::countNonZero(frameMask(frame, cam, FGToSource, wide)),
            cv::countNonZero(frameMask(frame, cam, FGToSource)));
  // The frame behind the source draws nothing.
  Mat4 behind = FGToSource;
  behind(2, 3) = -behind(2, 3);
  EXPECT_EQ(cv::countNonZero(frameMask(frame, cam, behind)), 200 * 150);
  Mat4 bad = FGToSource;
  bad(0, 0) = 2;
  EXPECT_THROW(frameMask(frame, cam, bad), InputError);
}

} // namespace
