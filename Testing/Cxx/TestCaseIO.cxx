// JSON and CSV files of Docs/Formats.md: round trips and one clear error per malformed input.
#include "Core/Error.h"
#include "IO/CaseIO.h"
#include "TestSupport.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>

using namespace mtfn;
using nlohmann::json;

namespace {

void writeText(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

/// Expect `f()` to throw InputError whose message contains every given fragment.
template <class F>
void expectInputError(F f, std::initializer_list<std::string> fragments) {
  try {
    f();
    ADD_FAILURE() << "no InputError thrown";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    for (const auto& frag : fragments) EXPECT_NE(msg.find(frag), std::string::npos) << "message: " << msg;
  }
}

Mat4 someRigid() {
  return makeRigid(Eigen::AngleAxisd(0.4, Vec3(1, -2, 0.5).normalized()).toRotationMatrix(), Vec3(10.5, -3.25, 640));
}

json readJson(const std::string& path) {
  std::ifstream in(path);
  return json::parse(in);
}

} // namespace

TEST(CaseIO, CArmRoundTripWithAllFields) {
  test::TempDir tmp;
  CArmSpec c;
  c.width = 1017;
  c.height = 1000;
  c.pixelSpacing = Vec2(0.29, 0.31);
  c.sid = 1000;
  c.principalPoint = Vec2(500.5, 498.25);
  c.sod = 600;
  c.angles = CArmSpec::Angles{-10, 5};
  c.intensity = CArmSpec::Intensity::Display;
  c.polarity = CArmSpec::Polarity::AttenuatingBright;
  c.i0 = 4095;
  c.flip = CArmSpec::Flip::Rot180;
  writeCArm(c, tmp.file("carm.json"));
  EXPECT_EQ(readJson(tmp.file("carm.json"))["format"], "mtfn-carm/1");
  const CArmSpec r = readCArm(tmp.file("carm.json"));
  EXPECT_EQ(r.width, 1017);
  EXPECT_EQ(r.height, 1000);
  EXPECT_EQ(r.pixelSpacing, c.pixelSpacing);
  EXPECT_EQ(r.sid, 1000);
  EXPECT_EQ(*r.principalPoint, *c.principalPoint);
  EXPECT_EQ(*r.sod, 600);
  EXPECT_EQ(r.angles->primary, -10);
  EXPECT_EQ(r.angles->secondary, 5);
  EXPECT_EQ(r.intensity, CArmSpec::Intensity::Display);
  EXPECT_EQ(r.polarity, CArmSpec::Polarity::AttenuatingBright);
  EXPECT_EQ(*r.i0, 4095);
  EXPECT_EQ(r.flip, CArmSpec::Flip::Rot180);
  EXPECT_EQ(r.camera().principalPoint(), *c.principalPoint);
}

TEST(CaseIO, MinimalCArmDefaults) {
  test::TempDir tmp;
  writeText(tmp.file("c.json"),
            R"({"image_size":[64,48],"pixel_spacing":[0.5,0.5],"sid":1100,"intensity":"line_integral"})");
  const CArmSpec c = readCArm(tmp.file("c.json"));
  EXPECT_FALSE(c.principalPoint);
  EXPECT_FALSE(c.sod);
  EXPECT_EQ(c.flip, CArmSpec::Flip::None);
  EXPECT_DOUBLE_EQ(c.camera().principalPoint().x(), 31.5);
}

TEST(CaseIO, CArmErrorsNameFileAndField) {
  test::TempDir tmp;
  const std::string p = tmp.file("carm.json");
  auto check = [&](const std::string& text, std::initializer_list<std::string> frags) {
    writeText(p, text);
    expectInputError([&] { readCArm(p); }, frags);
  };
  check(R"({"pixel_spacing":[0.5,0.5],"sid":1100,"intensity":"line_integral"})", {p, "image_size"});
  check(R"({"image_size":[64],"pixel_spacing":[0.5,0.5],"sid":1100,"intensity":"line_integral"})", {"image_size"});
  check(R"({"image_size":[64,0],"pixel_spacing":[0.5,0.5],"sid":1100,"intensity":"line_integral"})", {"image_size"});
  check(R"({"image_size":[64,48],"pixel_spacing":[0.5,-1],"sid":1100,"intensity":"line_integral"})", {"pixel_spacing"});
  check(R"({"image_size":[64,48],"pixel_spacing":[0.5,0.5],"sid":"far","intensity":"line_integral"})", {"sid"});
  check(R"({"image_size":[64,48],"pixel_spacing":[0.5,0.5],"sid":1100,"intensity":"log"})", {"intensity"});
  check(R"({"image_size":[64,48],"pixel_spacing":[0.5,0.5],"sid":1100,"intensity":"display"})", {"display"});
  check(R"({"image_size":[64,48],"pixel_spacing":[0.5,0.5],"sid":1100,"sod":1200,"intensity":"line_integral"})",
        {"sod"});
  check(R"({"image_size":[64,48], "pixel_spacing": )", {p, "not valid JSON"});
  expectInputError([&] { readCArm(tmp.file("absent.json")); }, {"absent.json", "cannot open"});
}

TEST(CaseIO, TruthInitAndPoseRoundTripExactly) {
  test::TempDir tmp;
  const CaseTruth t{someRigid(), invertRigid(someRigid())};
  writeTruth(t, tmp.file("truth.json"));
  const CaseTruth r = readTruth(tmp.file("truth.json"));
  EXPECT_EQ(r.FGToSource, t.FGToSource); // JSON doubles round-trip bit-exactly
  EXPECT_EQ(r.PatientToSource, t.PatientToSource);
  EXPECT_EQ(readPatientToSource(tmp.file("truth.json")), t.PatientToSource);
  writeInitPose(someRigid(), tmp.file("init.json"));
  EXPECT_EQ(readInitPose(tmp.file("init.json")), someRigid());
  EXPECT_EQ(readJson(tmp.file("init.json"))["format"], "mtfn-init/1");
}

TEST(CaseIO, MatrixErrors) {
  test::TempDir tmp;
  const std::string p = tmp.file("init.json");
  auto check = [&](const std::string& m, std::initializer_list<std::string> frags) {
    writeText(p, "{\"PatientToFG\": " + m + "}");
    expectInputError([&] { readInitPose(p); }, frags);
  };
  check("[[1,0,0,0],[0,1,0,0],[0,0,1,0]]", {p, "PatientToFG", "4 rows"});
  check("[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,1]]", {"PatientToFG", "4 rows of 4"});
  check("[[2,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]", {"PatientToFG", "not a rigid", "orthonormal"});
  check("[[-1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]", {"PatientToFG", "determinant"});
  check("[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1],[0,0,0,1]]", {"4 rows"});
  check("[[1,0,0,\"x\"],[0,1,0,0],[0,0,1,0],[0,0,0,1]]", {"PatientToFG"});
  writeText(p, "{\"PatientToFG\": [[1,0,0,NaN],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}");
  expectInputError([&] { readInitPose(p); }, {p, "not valid JSON"}); // JSON has no NaN literal
  writeText(p, "{}");
  expectInputError([&] { readInitPose(p); }, {"missing field 'PatientToFG'"});
}

TEST(CaseIO, FrameRoundTripAndErrors) {
  test::TempDir tmp;
  const FrameDefinition f = readFrame(MTFN_SOURCE_DIR "/Resources/Frames/MountingFrame19.frame.json");
  writeFrame(f, tmp.file("frame.json"));
  const FrameDefinition g = readFrame(tmp.file("frame.json"));
  ASSERT_EQ(g.fiducials.size(), f.fiducials.size());
  for (size_t i = 0; i < f.fiducials.size(); ++i) {
    EXPECT_EQ(g.fiducials[i].id, f.fiducials[i].id);
    EXPECT_EQ(g.fiducials[i].layer, f.fiducials[i].layer);
    EXPECT_EQ(g.fiducials[i].center, f.fiducials[i].center);
  }
  EXPECT_EQ(g.plates.size(), f.plates.size());
  EXPECT_EQ(g.layerGap, f.layerGap);
  const std::string p = tmp.file("bad.json");
  writeText(p, R"({"fiducials":[{"id":1,"layer":"middle","center":[0,0,0],"diameter":4}]})");
  expectInputError([&] { readFrame(p); }, {p, "fiducials[0].layer"});
  writeText(p, R"({"fiducials":[{"id":1,"layer":"top","center":[0,0],"diameter":4}]})");
  expectInputError([&] { readFrame(p); }, {"fiducials[0].center", "3 numbers"});
  writeText(
      p,
      R"({"fiducials":[{"id":1,"layer":"top","center":[0,0,0],"diameter":4},{"id":1,"layer":"top","center":[0,0,0],"diameter":4}]})");
  expectInputError([&] { readFrame(p); }, {"appears twice"});
  writeText(p, R"({"fiducials":[]})");
  expectInputError([&] { readFrame(p); }, {"fiducials"});
}

TEST(CaseIO, PyramidRoundTrip) {
  test::TempDir tmp;
  const PyramidDefinition p = readPyramid(MTFN_SOURCE_DIR "/Resources/Phantoms/Pyramid13.pyramid.json");
  ASSERT_EQ(p.spheres.size(), 13u);
  writePyramid(p, tmp.file("p.json"));
  const PyramidDefinition q = readPyramid(tmp.file("p.json"));
  ASSERT_EQ(q.spheres.size(), 13u);
  EXPECT_EQ(q.spheres[12].center, p.spheres[12].center);
  EXPECT_EQ(q.steps.size(), p.steps.size());
  EXPECT_EQ(q.sphereHU, p.sphereHU);
}

TEST(CaseIO, ResultRoundTripKeepsOnlyWhatWasProduced) {
  test::TempDir tmp;
  RegistrationResult r;
  r.method = RegistrationMethod::Pose;
  r.status = RegistrationStatus::Flagged;
  r.flags = {"low_fiducial_count"};
  r.FGToSource = someRigid();
  Mat34 P = Mat34::Random();
  r.P = P;
  r.fiducialsUsed = {1, 2, 5, 19};
  r.reprojectionRmsPx = 0.31;
  r.seconds = {{"total", 0.012}};
  writeResult(r, tmp.file("result.json"));
  const json j = readJson(tmp.file("result.json"));
  EXPECT_EQ(j["format"], "mtfn-result/1");
  EXPECT_FALSE(j.contains("PatientToSource"));
  EXPECT_FALSE(j.contains("similarity_cost"));
  const RegistrationResult s = readResult(tmp.file("result.json"));
  EXPECT_EQ(s.method, RegistrationMethod::Pose);
  EXPECT_EQ(s.status, RegistrationStatus::Flagged);
  EXPECT_EQ(s.flags, r.flags);
  EXPECT_EQ(*s.FGToSource, *r.FGToSource);
  EXPECT_EQ(*s.P, P);
  EXPECT_EQ(s.fiducialsUsed, r.fiducialsUsed);
  EXPECT_EQ(*s.reprojectionRmsPx, 0.31);
  EXPECT_FALSE(s.PatientToSource);
  EXPECT_EQ(s.seconds.at("total"), 0.012);
  writeText(tmp.file("bad.json"), R"({"method":"ours","status":"great"})");
  expectInputError([&] { readResult(tmp.file("bad.json")); }, {"status", "great"});
  writeText(tmp.file("bad.json"), R"({"method":"best","status":"ok"})");
  expectInputError([&] { readResult(tmp.file("bad.json")); }, {"method", "best"});
  writeText(tmp.file("bad.json"), R"({"method":"ours","status":"cancelled"})");
  expectInputError([&] { readResult(tmp.file("bad.json")); }, {"status", "cancelled"});
  // A cancelled registration is no result: refused, and nothing is written.
  r.status = RegistrationStatus::Cancelled;
  expectInputError([&] { writeResult(r, tmp.file("cancelled.json")); }, {"cancelled"});
  EXPECT_FALSE(std::filesystem::exists(tmp.file("cancelled.json")));
}

TEST(CaseIO, TargetsRoundTripAndErrors) {
  test::TempDir tmp;
  const std::vector<Vec3> t = {{1.5, -2.25, 300.125}, {0, 0, 0}, {-1e-3, 12345.5, 7}};
  writeTargets(t, tmp.file("t.csv"));
  EXPECT_EQ(readTargets(tmp.file("t.csv")), t);
  const std::string p = tmp.file("bad.csv");
  writeText(p, "a,b,c\n1,2,3\n");
  expectInputError([&] { readTargets(p); }, {p, "header"});
  writeText(p, "x,y,z\n1,2\n");
  expectInputError([&] { readTargets(p); }, {"line 2", "3 numbers"});
  writeText(p, "x,y,z\n1,2,3\n4,five,6\n");
  expectInputError([&] { readTargets(p); }, {"line 3", "five"});
  writeText(p, "x,y,z\r\n1,2,3\r\n\r\n");
  EXPECT_EQ(readTargets(p).size(), 1u); // CRLF files from spreadsheets are fine
}

TEST(CaseIO, WritesAreAtomic) {
  test::TempDir tmp;
  // Writing into a folder that does not exist fails cleanly and leaves nothing behind.
  expectInputError([&] { writeInitPose(Mat4::Identity(), tmp.file("missing/init.json")); }, {"init.json"});
  writeInitPose(Mat4::Identity(), tmp.file("init.json"));
  int files = 0;
  for (auto& e : std::filesystem::directory_iterator(tmp.path())) files += e.is_regular_file();
  EXPECT_EQ(files, 1); // no temporary sibling left
}
