// mtfn serve and mtfn igtl-receive end to end: the replay server as a separate process read
// by the receive command, JSON checked against the recording; bad input and no server.
#include "TestIGTLSupport.h"
#include "TestSupport.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>

using namespace mtfn;

namespace {

/// 30 frames at 20 Hz: NeedleToTracker moving along x (every 5th frame MISSING), a
/// ReferenceToTracker that stays put, 8x4 images whose first pixel is the frame number.
std::string writeSession(const test::TempDir& dir) {
  const std::string path = dir.file("session.igs.mha");
  std::ofstream out(path, std::ios::binary);
  out << "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\nCompressedData = False\n"
      << "ElementSpacing = 0.29 0.29 1\nDimSize = 8 4 30\nElementNumberOfChannels = 1\nElementType = MET_UCHAR\n";
  for (int f = 0; f < 30; ++f) {
    char p[32];
    std::snprintf(p, sizeof p, "Seq_Frame%04d_", f);
    out << p << "NeedleToTrackerTransform = 1 0 0 " << f << " 0 1 0 2 0 0 1 3 0 0 0 1\n"
        << p << "NeedleToTrackerTransformStatus = " << (f % 5 == 4 ? "MISSING" : "OK") << "\n"
        << p << "ReferenceToTrackerTransform = 1 0 0 100 0 1 0 0 0 0 1 0 0 0 0 1\n"
        << p << "Timestamp = " << 50 + 0.05 * f << "\n";
  }
  out << "ElementDataFile = LOCAL\n";
  for (int f = 0; f < 30; ++f) {
    std::string frame(32, char(200));
    frame[0] = char(f);
    out << frame;
  }
  return path;
}

} // namespace

TEST(IGTLCommands, ServeIsReadBackByIgtlReceive) {
  test::TempDir dir;
  const std::string session = writeSession(dir);
  const int port = test::freeLoopbackPort();
  test::ChildProcess server({MTFN_CLI, "serve", session, "--port", std::to_string(port), "--wait-for-client", "--json"},
                            dir.file("serve.log"));
  const auto r = test::runCli("igtl-receive --port " + std::to_string(port) + " --duration 3 --json");
  ASSERT_EQ(r.exitCode, 0) << r.out << r.err << test::readFileBytes(dir.file("serve.log"));
  const auto j = nlohmann::json::parse(r.out);
  std::map<std::string, nlohmann::json> byName;
  for (const auto& d : j["devices"]) byName[d["name"].get<std::string>() + "/" + d["type"].get<std::string>()] = d;
  ASSERT_TRUE(byName.count("NeedleToTracker/TRANSFORM")) << r.out;
  const auto& needle = byName["NeedleToTracker/TRANSFORM"];
  EXPECT_EQ(needle["count"], 30); // a version-2 client also gets the MISSING ones
  EXPECT_EQ(needle["header_version"], 2);
  EXPECT_EQ(needle["tool_status"], "MISSING"); // frame 29
  EXPECT_NEAR(needle["translation_mm"][0].get<double>(), 29.0, 1e-6);
  EXPECT_NEAR(needle["last_timestamp"].get<double>(), 50 + 0.05 * 29, 1e-6);
  EXPECT_GT(needle["rate_hz"].get<double>(), 10.0); // recorded at 20 Hz
  const auto& ref = byName["ReferenceToTracker/TRANSFORM"];
  EXPECT_EQ(ref["count"], 30);
  EXPECT_NEAR(ref["translation_mm"][0].get<double>(), 100.0, 1e-6);
  const auto& image = byName["Image_Reference/IMAGE"];
  EXPECT_EQ(image["count"], 30);
  EXPECT_EQ(image["image_size"], nlohmann::json({8, 4, 1}));
  EXPECT_EQ(image["image_scalar"], "uint8");
  EXPECT_NEAR(image["image_spacing_mm"][0].get<double>(), 0.29, 1e-6);
  EXPECT_EQ(j["bad_crc"], 0);
  EXPECT_EQ(j["out_of_sync"], 0);
  // The same stream to a version-1 client: the MISSING frames are not sent.
  server.stop();
  test::ChildProcess server2({MTFN_CLI, "serve", session, "--port", std::to_string(port), "--wait-for-client"},
                             dir.file("serve2.log"));
  const auto r1 = test::runCli("igtl-receive --port " + std::to_string(port) + " --duration 3 --json --v1");
  ASSERT_EQ(r1.exitCode, 0) << r1.out << r1.err;
  const auto j1 = nlohmann::json::parse(r1.out);
  for (const auto& d : j1["devices"])
    if (d["name"] == "NeedleToTracker") {
      EXPECT_EQ(d["count"], 24);
      EXPECT_EQ(d["header_version"], 1);
      EXPECT_TRUE(d["tool_status"].is_null());
    }
}

TEST(IGTLCommands, NoServerBadRecordingAndBadAddress) {
  const int port = test::freeLoopbackPort();
  const auto none = test::runCli("igtl-receive --port " + std::to_string(port) + " --duration 0.5");
  EXPECT_EQ(none.exitCode, 3) << none.err;
  EXPECT_NE(none.err.find("could not connect"), std::string::npos) << none.err;
  test::TempDir dir;
  const std::string bad = dir.file("bad.igs.mha");
  std::ofstream(bad) << "ObjectType = Image\nDimSize = 0 0 1\nSeq_Frame0000_Timestamp = 1\n"; // no ElementDataFile
  const auto r = test::runCli("serve '" + bad + "' --port 0");
  EXPECT_EQ(r.exitCode, 2) << r.err;
  EXPECT_NE(r.err.find("ElementDataFile"), std::string::npos) << r.err;
  const std::string good = writeSession(dir);
  const auto a = test::runCli("serve '" + good + "' --port 0 --address 203.0.113.7");
  EXPECT_EQ(a.exitCode, 2) << a.err;
  EXPECT_NE(a.err.find("cannot listen on 203.0.113.7"), std::string::npos) << a.err;
}
