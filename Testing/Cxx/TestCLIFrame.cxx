// mtfn frame generate | check end to end: a generated layout is written, read back and
// passes; a symmetric one is refused with exit code 4 and the reason; bad input exits 2.
#include "IO/CaseIO.h"
#include "TestSupport.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>

using namespace mtfn;
using test::runCli;

TEST(CLIFrame, GenerateThenCheckPassesAndASymmetricLayoutIsRefused) {
  test::TempDir tmp;
  const std::string frame = tmp.file("new.frame.json");
  const auto g = runCli("frame generate -o " + frame + " --seed 3 --step 20");
  ASSERT_EQ(g.exitCode, 0) << g.err;
  const FrameDefinition f = readFrame(frame);
  EXPECT_EQ(f.fiducials.size(), 19u);
  const auto c = runCli("frame check " + frame + " --step 20 --json");
  ASSERT_EQ(c.exitCode, 0) << c.err;
  const auto j = nlohmann::json::parse(c.out);
  EXPECT_EQ(j["verdict"], "ok");
  EXPECT_GE(j["worst_margin_px"].get<double>(), 3.0);
  EXPECT_EQ(j["views"], 25);

  // The generated layout mirrored into a 180-degree twin of itself: refused.
  FrameDefinition sym = f;
  sym.fiducials.clear();
  for (const Fiducial& fid : f.fiducials) {
    if (fid.center.x() < 0) continue;
    Fiducial a = fid, b = fid;
    b.center.x() = -a.center.x();
    b.center.y() = -a.center.y();
    a.id = int(sym.fiducials.size()) + 1;
    sym.fiducials.push_back(a);
    b.id = int(sym.fiducials.size()) + 1;
    sym.fiducials.push_back(b);
  }
  writeFrame(sym, tmp.file("sym.frame.json"));
  const auto s = runCli("frame check " + tmp.file("sym.frame.json") + " --step 20");
  EXPECT_EQ(s.exitCode, 4) << s.out << s.err;
  EXPECT_NE(s.out.find("confusable"), std::string::npos) << s.out;
  EXPECT_NE(s.out.find("verdict: refused"), std::string::npos) << s.out;

  std::ofstream(tmp.file("bad.json")) << "{\"fiducials\": 3}";
  EXPECT_EQ(runCli("frame check " + tmp.file("bad.json")).exitCode, 2);
  EXPECT_EQ(runCli("frame generate -o " + tmp.file("x.json") + " --counts 80 9").exitCode, 2);
}
