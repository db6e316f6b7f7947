// The monitor's gantry angles checked against the C-arm pose (Docs/Monitor.md "Cross-check
// with the pose"). Oracle: poses built from known angles with sourceToLPSFromAngles and the
// nominal FG mounting; the two misreads the OCR study found valid on its held-out seed
// (LAO 0 read as 6, LAO 17.8 as 178) must be refused.
#include "Core/Error.h"
#include "Geometry/CArmPose.h"
#include "Monitor/ReadingCrossCheck.h"

#include <gtest/gtest.h>

#include <algorithm>

namespace mtfn {
namespace {

constexpr double kDeg = M_PI / 180;

/// T_FG^Source of a C-arm at the given angles with the FG in its nominal mounting 40 mm
/// below a table isocentre.
Mat4 fgToSourceAt(double primaryDeg, double secondaryDeg) {
  const Vec3 iso(5, 120, -30);
  const Mat4 sourceToLPS = sourceToLPSFromAngles(primaryDeg * kDeg, secondaryDeg * kDeg, 600, iso);
  const Mat4 fgToLPS = fgToLPSNominal(iso + Vec3(0, 40, 0));
  return invertRigid(sourceToLPS) * fgToLPS;
}

FieldReading angleField(const std::string& name, MonitorFieldKind kind, double value, bool valid = true) {
  FieldReading f;
  f.name = name;
  f.kind = kind;
  f.value = value;
  f.valid = valid;
  f.held = !valid;
  return f;
}

MonitorReading readingOf(double primary, double secondary) {
  MonitorReading r;
  r.fields = {angleField("primary", MonitorFieldKind::Primary, primary),
              angleField("secondary", MonitorFieldKind::Secondary, secondary)};
  r.primaryDeg = primary;
  r.secondaryDeg = secondary;
  return r;
}

bool hasFlag(const FieldReading& f, const std::string& flag) {
  return std::find(f.flags.begin(), f.flags.end(), flag) != f.flags.end();
}

TEST(MonitorCrossCheck, AgreeingAnglesStayValid) {
  for (const auto& [p, s] : std::vector<std::pair<double, double>>{{0, 0}, {30, -15}, {-42.5, 20}, {17.8, 0}}) {
    MonitorReading r = readingOf(p + 0.5, s - 0.5); // within the display's rounding and the mounting
    const ReadingCrossCheck c = crossCheckAngles(r, fgToSourceAt(p, s));
    EXPECT_NEAR(c.primary.poseDeg, p, 1e-9);
    EXPECT_NEAR(c.secondary.poseDeg, s, 1e-9);
    EXPECT_FALSE(c.primary.disagrees);
    EXPECT_FALSE(c.secondary.disagrees);
    EXPECT_TRUE(r.fields[0].valid && r.fields[1].valid);
    EXPECT_TRUE(r.primaryDeg && r.secondaryDeg);
    EXPECT_TRUE(r.flags.empty());
  }
}

TEST(MonitorCrossCheck, TheStudysWrongButValidReadingsAreRefused) {
  // LAO 0 read as LAO 6 (a 0 read as 6 under blur).
  MonitorReading zero = readingOf(6, 0);
  ReadingCrossCheck c = crossCheckAngles(zero, fgToSourceAt(0, 0));
  EXPECT_TRUE(c.primary.disagrees);
  EXPECT_FALSE(c.secondary.disagrees);
  EXPECT_FALSE(zero.fields[0].valid);
  EXPECT_FALSE(zero.fields[0].value);
  EXPECT_TRUE(hasFlag(zero.fields[0], "disagrees_with_pose"));
  EXPECT_FALSE(zero.primaryDeg);
  EXPECT_TRUE(zero.secondaryDeg);
  EXPECT_EQ(zero.flags, std::vector<std::string>{"primary:disagrees_with_pose"});
  // LAO 17.8 read as LAO 178 (a dropped decimal point).
  MonitorReading point = readingOf(178, 0);
  c = crossCheckAngles(point, fgToSourceAt(17.8, 0));
  EXPECT_TRUE(c.primary.disagrees);
  EXPECT_NEAR(*c.primary.readDeg, 178, 1e-12);
  EXPECT_FALSE(point.primaryDeg);
  // CRA 12 read as CAU 12 (a sign or label misread) on the secondary axis.
  MonitorReading sign = readingOf(0, -12);
  c = crossCheckAngles(sign, fgToSourceAt(0, 12));
  EXPECT_TRUE(c.secondary.disagrees);
  EXPECT_FALSE(sign.secondaryDeg);
  EXPECT_TRUE(sign.primaryDeg);
}

TEST(MonitorCrossCheck, TheToleranceAndTheWrapAroundAreHonoured) {
  MonitorReading r = readingOf(33, 0);
  ReadingCrossCheckOptions o;
  o.toleranceDeg = 4;
  EXPECT_FALSE(crossCheckAngles(r, fgToSourceAt(30, 0), o).primary.disagrees); // 3 deg apart
  r = readingOf(35, 0);
  EXPECT_TRUE(crossCheckAngles(r, fgToSourceAt(30, 0), o).primary.disagrees); // 5 deg apart
  // -179.5 and +179.8 are 0.7 deg apart across the +-180 seam.
  r = readingOf(-179.5, 0);
  EXPECT_FALSE(crossCheckAngles(r, fgToSourceAt(179.8, 0), o).primary.disagrees);
}

TEST(MonitorCrossCheck, HeldValuesAndOtherFieldsAreLeftAlone) {
  MonitorReading r;
  r.fields = {angleField("primary", MonitorFieldKind::Primary, 50, /*valid*/ false),
              angleField("sid", MonitorFieldKind::Sid, 1000)};
  r.primaryDeg = 50;
  r.sidMm = 1000;
  const ReadingCrossCheck c = crossCheckAngles(r, fgToSourceAt(0, 0));
  EXPECT_FALSE(c.primary.disagrees);
  EXPECT_FALSE(c.primary.readDeg) << "a held value is not this frame's reading";
  EXPECT_TRUE(r.primaryDeg);
  EXPECT_TRUE(r.fields[1].valid);
  EXPECT_TRUE(r.flags.empty());
}

TEST(MonitorCrossCheck, AFGMountedOtherwiseIsConfigured) {
  // The FG turned by 180 deg about the table's vertical axis (its +y toward the feet).
  const Vec3 iso(0, 0, 0);
  Mat3 turned;
  turned.col(0) = Vec3(-1, 0, 0);
  turned.col(1) = Vec3(0, 0, -1);
  turned.col(2) = Vec3(0, -1, 0);
  const Mat4 fgToLPS = makeRigid(turned, iso + Vec3(0, 40, 0));
  const Mat4 FGToSource = invertRigid(sourceToLPSFromAngles(25 * kDeg, 10 * kDeg, 600, iso)) * fgToLPS;
  MonitorReading r = readingOf(25, 10);
  EXPECT_TRUE(crossCheckAngles(r, FGToSource).primary.disagrees) << "the nominal mounting assumed";
  r = readingOf(25, 10);
  ReadingCrossCheckOptions o;
  o.fgToTableRotation = turned;
  const ReadingCrossCheck c = crossCheckAngles(r, FGToSource, o);
  EXPECT_FALSE(c.primary.disagrees);
  EXPECT_FALSE(c.secondary.disagrees);
}

TEST(MonitorCrossCheck, ANonRigidPoseIsAnInputError) {
  MonitorReading r = readingOf(0, 0);
  Mat4 scaled = fgToSourceAt(0, 0);
  scaled.topLeftCorner<3, 3>() *= 1.1;
  EXPECT_THROW(crossCheckAngles(r, scaled), InputError);
  Mat4 nan = fgToSourceAt(0, 0);
  nan(0, 3) = std::nan("");
  EXPECT_THROW(crossCheckAngles(r, nan), InputError);
}

} // namespace
} // namespace mtfn
