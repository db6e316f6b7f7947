// mtfn pose end to end with the view's report (issue 11 item 2): a posed view prints and
// writes spheres expected in view, detected, matched and each rejected blob with its
// reason; a view that cannot be posed (the frame mostly outside the image, a mirrored
// image) is refused with the reason, result.json says failed / no_pose, never a pose.
// Oracle: the analytic frame image's true pose and the distractor's place.
#include "IO/CaseFolder.h"
#include "IO/CaseIO.h"
#include "IO/VolumeIO.h"
#include "Simulation/CaseScenario.h"
#include "Simulation/FrameProjector.h"
#include "TestSupport.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>

using namespace mtfn;
using test::runCli;

namespace {

/// A case folder holding the bundled frame's analytic image (line integrals, light noise)
/// for the scenario's pose, with `edit` applied to the image.
std::string writeFrameCase(const test::TempDir& tmp, const std::string& name, const CaseScenario& s,
                           const std::function<void(cv::Mat&)>& edit) {
  CaseFolderContent c;
  c.frame = readFrame(MTFN_SOURCE_DIR "/Resources/Frames/MountingFrame19.frame.json");
  c.carm.width = c.carm.height = 1017;
  c.carm.pixelSpacing = Vec2(0.29, 0.29);
  c.carm.sid = 1000;
  const Mat4 T = makeCasePoses(s, Vec3::Zero()).FGToSource;
  cv::Mat L = frameLineIntegral(c.frame, c.carm.camera(), T);
  cv::Mat noise(L.size(), CV_32F);
  cv::theRNG().state = 7;
  cv::randn(noise, 0, 0.005);
  L += noise;
  edit(L);
  c.fluoro = L;
  const std::string ct = tmp.file(name + "_ct.nrrd");
  writeVolume(VolumeF({4, 4, 4}, Vec3(1, 1, 1), Vec3(-1.5, -1.5, -1.5), Mat3::Identity(), -1000.0f), ct);
  c.ctPath = ct;
  const std::string dir = tmp.file(name);
  writeCase(dir, c);
  return dir;
}

} // namespace

TEST(CLIPose, ReportsEachRejectedBlobAndRefusesWithTheReason) {
  test::TempDir tmp;
  // A metal bead far from every sphere: detected, and rejected by the gate.
  const std::string ok = writeFrameCase(tmp, "ok", CaseScenario{}, [](cv::Mat& L) {
    cv::circle(L, cv::Point(120, 900), 14, cv::Scalar(0.25), cv::FILLED, cv::LINE_AA);
  });
  const auto r = runCli("pose " + ok + " --json --report " + tmp.file("report.json"));
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["status"], "ok");
  EXPECT_EQ(j["fiducials_used"].size(), 19u);
  const auto& rep = j["report"];
  EXPECT_EQ(rep["expected_in_view"], 19);
  EXPECT_EQ(rep["matched"], 19);
  // Every other blob is rejected with a reason, the bead (far from every sphere) by the gate.
  EXPECT_EQ(rep["rejected"].size(), rep["detected"].get<size_t>() - 19);
  int gate = 0;
  for (const auto& b : rep["rejected"]) gate += b["why"] == "gate";
  EXPECT_GE(gate, 1) << rep.dump();
  EXPECT_EQ(nlohmann::json::parse(std::ifstream(tmp.file("report.json")))["matched"], 19);
  const auto text = runCli("pose " + ok);
  EXPECT_NE(text.out.find("19 in view"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("19 matched; rejected:"), std::string::npos) << text.out;

  // Only a 150 px square of the image holds anything (a collimated view): too few spheres,
  // refused with the reason.
  const std::string few = writeFrameCase(tmp, "few", CaseScenario{}, [](cv::Mat& L) {
    cv::Mat keep = L(cv::Rect(433, 433, 150, 150)).clone();
    L.setTo(0);
    keep.copyTo(L(cv::Rect(433, 433, 150, 150)));
  });
  const auto f = runCli("pose " + few + " --json");
  EXPECT_EQ(f.exitCode, 3) << f.out << f.err;
  const auto fj = nlohmann::json::parse(f.out.substr(0, f.out.find('\n')));
  EXPECT_EQ(fj["status"], "refused");
  EXPECT_FALSE(fj["refusal"].get<std::string>().empty());
  EXPECT_NE(f.err.find("refused"), std::string::npos) << f.err;
  const RegistrationResult fr = readResult(few + "/result.json");
  EXPECT_EQ(fr.status, RegistrationStatus::Failed);
  EXPECT_FALSE(fr.FGToSource.has_value());
  EXPECT_NE(std::find(fr.flags.begin(), fr.flags.end(), "pose_refused"), fr.flags.end());

  // The image stored mirrored: refused as mirrored, with the fix.
  const std::string mir = writeFrameCase(tmp, "mirrored", CaseScenario{}, [](cv::Mat& L) { cv::flip(L, L, 1); });
  const auto m = runCli("pose " + mir + " --json");
  EXPECT_EQ(m.exitCode, 3) << m.out << m.err;
  const auto mj = nlohmann::json::parse(m.out.substr(0, m.out.find('\n')));
  EXPECT_NE(mj["refusal"].get<std::string>().find("flip"), std::string::npos) << mj.dump();
  const RegistrationResult mr = readResult(mir + "/result.json");
  EXPECT_NE(std::find(mr.flags.begin(), mr.flags.end(), "image_mirrored"), mr.flags.end());
}
