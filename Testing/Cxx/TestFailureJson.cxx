// Failure injection into every JSON input (Docs/BadInput.md): each reader of Logic/IO gets
// a valid file written by its own writer (or shipped in Resources/), then one field at a
// time replaced by a non-finite number (1e999 overflows a double, NaN and Infinity are not
// JSON), a scaled, sheared, reflected or singular matrix, a wrong shape, zero or negative
// sizes. Oracle: an InputError that names the file and the field (or, for text JSON cannot
// parse, the line), never a value accepted.
#include "TestSupport.h"

#include "Core/Error.h"
#include "Geometry/RigidTransform.h"
#include "IO/CalibrationFiles.h"
#include "IO/CaseIO.h"
#include "IO/MonitorLayoutIO.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

namespace {

namespace fs = std::filesystem;
using namespace mtfn;
using mtfn::test::expectInputError;
using nlohmann::json;

json load(const std::string& path) {
  std::ifstream in(path);
  return json::parse(in);
}

void save(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
}

/// `base` with the value at JSON pointer `at` replaced by the literal text `raw`.
std::string withRaw(json base, const std::string& at, const std::string& raw) {
  base[json::json_pointer(at)] = "@@INJECTED@@";
  std::string text = base.dump(2);
  const std::string mark = "\"@@INJECTED@@\"";
  text.replace(text.find(mark), mark.size(), raw);
  return text;
}

/// One reader of the project's JSON files with a valid file to start from.
struct JsonInput {
  std::string name; ///< file kind, for messages
  std::function<void(const std::string&)> writeValid;
  std::function<void(const std::string&)> read;
  std::vector<std::string> rigidFields;    ///< JSON pointers to 4x4 rigid transforms
  std::vector<std::string> numberFields;   ///< JSON pointers to finite numbers
  std::vector<std::string> positiveFields; ///< JSON pointers to numbers that must be > 0
};

Mat4 somePose() {
  Mat4 T = Mat4::Identity();
  T.topLeftCorner<3, 3>() = rotationFromEulerXYZ(Vec3(0.1, -0.2, 0.3));
  T.topRightCorner<3, 1>() = Vec3(10, -20, 900);
  return T;
}

std::vector<JsonInput> everyJsonInput() {
  const std::string resources = std::string(MTFN_SOURCE_DIR) + "/Resources/";
  auto copyOf = [](const std::string& from) {
    return [from](const std::string& to) { fs::copy_file(from, to, fs::copy_options::overwrite_existing); };
  };
  std::vector<JsonInput> inputs;
  inputs.push_back({"carm.json",
                    [](const std::string& p) {
                      CArmSpec c;
                      c.width = 1017;
                      c.height = 1017;
                      c.pixelSpacing = Vec2(0.29, 0.29);
                      c.sid = 1000;
                      c.sod = 700;
                      c.principalPoint = Vec2(508, 508);
                      c.angles = CArmSpec::Angles{10, -5};
                      writeCArm(c, p);
                    },
                    [](const std::string& p) { readCArm(p); },
                    {},
                    {"/principal_point/0", "/angles/primary", "/angles/secondary"},
                    {"/sid", "/sod", "/pixel_spacing/1"}});
  inputs.push_back({"frame.json",
                    copyOf(resources + "Frames/MountingFrame19.frame.json"),
                    [](const std::string& p) { readFrame(p); },
                    {},
                    {"/fiducials/3/center/2", "/fiducial_hu"},
                    {"/fiducials/0/diameter", "/layer_gap"}});
  inputs.push_back({"pyramid.json",
                    copyOf(resources + "Phantoms/Pyramid13.pyramid.json"),
                    [](const std::string& p) { readPyramid(p); },
                    {},
                    {"/spheres/4/center/0", "/sphere_hu", "/body_hu", "/steps/0/center/1"},
                    {"/spheres/0/diameter"}});
  inputs.push_back({"init.json",
                    [](const std::string& p) { writeInitPose(somePose(), p); },
                    [](const std::string& p) { readInitPose(p); },
                    {"/PatientToFG"},
                    {},
                    {}});
  inputs.push_back({"correction.json",
                    [](const std::string& p) { writeCorrection(somePose(), "case/result.json", p); },
                    [](const std::string& p) { readInitPose(p); },
                    {"/PatientToFG"},
                    {},
                    {}});
  inputs.push_back({"truth.json",
                    [](const std::string& p) {
                      writeTruth({somePose(), somePose()}, p);
                    },
                    [](const std::string& p) { readTruth(p); },
                    {"/FGToSource", "/PatientToSource"},
                    {},
                    {}});
  inputs.push_back({"pose.json (mtfn drr)",
                    [](const std::string& p) {
                      writeTruth({somePose(), somePose()}, p);
                    },
                    [](const std::string& p) { readPatientToSource(p); },
                    {"/PatientToSource"},
                    {},
                    {}});
  inputs.push_back({"result.json",
                    [](const std::string& p) {
                      RegistrationResult r;
                      r.method = RegistrationMethod::Ours;
                      r.FGToSource = somePose();
                      r.PatientToSource = somePose();
                      r.P = Mat34::Identity();
                      r.reprojectionRmsPx = 0.3;
                      r.similarityCost = -0.5;
                      r.seconds["total"] = 2;
                      writeResult(r, p);
                    },
                    [](const std::string& p) { readResult(p); },
                    {"/FGToSource", "/PatientToSource"},
                    {"/reprojection_rms_px", "/similarity_cost", "/seconds/total", "/P/1/3"},
                    {}});
  inputs.push_back({"result.json (FGToSource of a pose)",
                    [](const std::string& p) {
                      RegistrationResult r;
                      r.method = RegistrationMethod::Pose;
                      r.FGToSource = somePose();
                      writeResult(r, p);
                    },
                    [](const std::string& p) { readFGToSource(p); },
                    {"/FGToSource"},
                    {},
                    {}});
  inputs.push_back({"TrackerToFG.json",
                    [](const std::string& p) {
                      TrackerCalibrationRecord r;
                      r.trackerToFG = somePose();
                      r.date = "2026-01-01T00:00:00Z";
                      r.freMm = 0.2;
                      r.treLooMm = 0.3;
                      r.points.push_back({1, Vec3(1, 2, 3), Vec3(4, 5, 6), 0.1, 0.2});
                      writeTrackerCalibration(r, p);
                    },
                    [](const std::string& p) { readTrackerCalibration(p); },
                    {"/TrackerToFG"},
                    {"/FRE_mm", "/TRE_LOO_mm", "/points/0/tracker_mm/1", "/points/0/fg_mm/2"},
                    {}});
  inputs.push_back({"tip.json (tool calibration)",
                    [](const std::string& p) {
                      ToolCalibrationRecord r;
                      r.name = "NeedleTipToNeedle";
                      r.tool = "NeedleToTracker";
                      r.tipToTool.topRightCorner<3, 1>() = Vec3(0, 0, 120);
                      writeToolCalibration(r, p);
                    },
                    [](const std::string& p) { readToolCalibration(p); },
                    {"/NeedleTipToNeedle"},
                    {"/rms_error_mm", "/pivot_point_tracker_mm/0", "/rotation_spread_deg"},
                    {}});
  inputs.push_back({"monitor layout",
                    copyOf(resources + "MonitorLayouts/simulated.json"),
                    [](const std::string& p) { readMonitorLayout(p); },
                    {},
                    {"/fields/0/region/0", "/fields/1/region/3"},
                    {}});
  return inputs;
}

/// The field a JSON pointer names, without trailing array indices ("/P/1/3" -> "P").
std::string lastKey(std::string pointer) {
  for (;;) {
    const std::string k = pointer.substr(pointer.rfind('/') + 1);
    if (k.empty() || !std::isdigit(static_cast<unsigned char>(k[0]))) return k;
    pointer = pointer.substr(0, pointer.rfind('/'));
  }
}

std::string matrixText(const Mat4& M) {
  return json(std::vector<std::vector<double>>{{M(0, 0), M(0, 1), M(0, 2), M(0, 3)},
                                               {M(1, 0), M(1, 1), M(1, 2), M(1, 3)},
                                               {M(2, 0), M(2, 1), M(2, 2), M(2, 3)},
                                               {M(3, 0), M(3, 1), M(3, 2), M(3, 3)}})
      .dump();
}

// Every file is valid as written: the injections below are the only cause of the errors.
TEST(FailureJson, EveryReaderAcceptsItsValidFile) {
  mtfn::test::TempDir tmp;
  for (const JsonInput& in : everyJsonInput()) {
    const std::string p = tmp.file("valid.json");
    in.writeValid(p);
    EXPECT_NO_THROW(in.read(p)) << in.name;
  }
}

TEST(FailureJson, NonRigidSingularAndNonFiniteMatricesNameFileAndField) {
  mtfn::test::TempDir tmp;
  Mat4 scaled = somePose();
  scaled.topLeftCorner<3, 3>() *= 1.01;
  Mat4 sheared = somePose();
  sheared(0, 1) += 0.2;
  Mat4 reflected = somePose();
  reflected.col(0) *= -1;
  Mat4 singular = Mat4::Zero();
  singular(3, 3) = 1;
  Mat4 zero = Mat4::Zero();
  Mat4 projective = somePose();
  projective(3, 0) = 0.01;
  struct Bad {
    std::string what, text, fragment;
  };
  const std::vector<Bad> bad{{"scaled by 1.01", matrixText(scaled), "not orthonormal"},
                             {"sheared", matrixText(sheared), "not orthonormal"},
                             {"a reflection", matrixText(reflected), "determinant"},
                             {"singular", matrixText(singular), "not orthonormal"},
                             {"all zero", matrixText(zero), "last row"},
                             {"projective last row", matrixText(projective), "last row"},
                             {"3 rows", "[[1,0,0,0],[0,1,0,0],[0,0,1,0]]", "4 rows of 4"},
                             {"a string entry", "[[1,0,0,\"0\"],[0,1,0,0],[0,0,1,0],[0,0,0,1]]", "4 rows of 4"},
                             {"not an array", "\"identity\"", "4 rows of 4"}};
  int tried = 0;
  for (const JsonInput& in : everyJsonInput()) {
    const std::string p = tmp.file("base.json");
    in.writeValid(p);
    const json base = load(p);
    for (const std::string& at : in.rigidFields) {
      for (const Bad& b : bad) {
        SCOPED_TRACE(in.name + " " + at + " " + b.what);
        save(p, withRaw(base, at, b.text));
        expectInputError([&] { in.read(p); }, p, "'" + lastKey(at) + "'");
        expectInputError([&] { in.read(p); }, p, b.fragment);
        ++tried;
      }
      // Non-finite entries: JSON has no NaN or Infinity, and 1e999 overflows a double.
      for (const char* raw : {"1e999", "-1e999", "NaN", "Infinity"}) {
        SCOPED_TRACE(in.name + " " + at + " " + raw);
        json m = base[json::json_pointer(at)];
        m[0][3] = "@@INJECTED@@";
        std::string entry = m.dump();
        entry.replace(entry.find("\"@@INJECTED@@\""), 14, raw);
        save(p, withRaw(base, at, entry));
        expectInputError([&] { in.read(p); }, p, "not valid JSON");
        expectInputError([&] { in.read(p); }, p, "line ");
        ++tried;
      }
    }
  }
  EXPECT_GE(tried, 10 * 13);
}

TEST(FailureJson, NonFiniteNumbersAreRefusedWithTheLine) {
  mtfn::test::TempDir tmp;
  for (const JsonInput& in : everyJsonInput()) {
    const std::string p = tmp.file("base.json");
    in.writeValid(p);
    const json base = load(p);
    std::vector<std::string> fields = in.numberFields;
    fields.insert(fields.end(), in.positiveFields.begin(), in.positiveFields.end());
    for (const std::string& at : fields) {
      for (const char* raw : {"1e999", "-1e999", "NaN", "-Infinity"}) {
        SCOPED_TRACE(in.name + " " + at + " " + raw);
        const std::string text = withRaw(base, at, raw);
        save(p, text);
        // The line of the injected token, 1-based.
        const size_t pos = text.find(raw);
        const std::string line = "line " + std::to_string(1 + std::count(text.begin(), text.begin() + pos, '\n'));
        expectInputError([&] { in.read(p); }, p, line);
      }
      SCOPED_TRACE(in.name + " " + at + " as a string");
      save(p, withRaw(base, at, "\"12\""));
      expectInputError([&] { in.read(p); }, p, lastKey(at));
    }
  }
}

TEST(FailureJson, ZeroAndNegativeSizesNameTheField) {
  mtfn::test::TempDir tmp;
  for (const JsonInput& in : everyJsonInput()) {
    const std::string p = tmp.file("base.json");
    in.writeValid(p);
    const json base = load(p);
    for (const std::string& at : in.positiveFields) {
      for (const char* raw : {"0", "-1", "-0.0", "-1e-300"}) {
        SCOPED_TRACE(in.name + " " + at + " " + raw);
        save(p, withRaw(base, at, raw));
        expectInputError([&] { in.read(p); }, p, lastKey(at));
      }
    }
  }
}

// A projection matrix must be a camera: finite with an invertible left 3x3. A singular P
// would send every needle point to one line of the roadmap.
TEST(FailureJson, SingularProjectionMatrixIsRefused) {
  mtfn::test::TempDir tmp;
  const std::string p = tmp.file("result.json");
  RegistrationResult r;
  r.method = RegistrationMethod::Pose;
  r.FGToSource = somePose();
  r.P = Mat34::Identity();
  writeResult(r, p);
  const json base = load(p);
  for (const std::string P :
       {"[[1,0,0,5],[0,1,0,5],[0,0,0,1]]", "[[0,0,0,0],[0,0,0,0],[0,0,0,0]]", "[[1,2,3,4],[2,4,6,8],[0,0,1,1]]"}) {
    SCOPED_TRACE(P);
    save(p, withRaw(base, "/P", P));
    expectInputError([&] { readResult(p); }, p, "field 'P' is singular");
  }
  save(p, withRaw(base, "/P", "[[1,0,0],[0,1,0],[0,0,1]]"));
  expectInputError([&] { readResult(p); }, p, "'P' must be 3 rows of 4");
}

// An image size no detector has (or one that would overflow an int) is a corrupt file.
TEST(FailureJson, ImplausibleImageSizeIsRefused) {
  mtfn::test::TempDir tmp;
  const std::string p = tmp.file("carm.json");
  CArmSpec c;
  c.width = c.height = 1000;
  c.sid = 1000;
  writeCArm(c, p);
  const json base = load(p);
  for (const std::string size :
       {"[4294967297, 1000]", "[1000, 100000]", "[0, 1000]", "[-5, 1000]", "[1000.5, 1000]", "[1000]"}) {
    SCOPED_TRACE(size);
    save(p, withRaw(base, "/image_size", size));
    expectInputError([&] { readCArm(p); }, p, "'image_size'");
  }
}

// Text that is not JSON at all: empty, cut short, binary, a UTF-8 BOM with garbage.
TEST(FailureJson, TruncatedAndGarbageFilesNameTheFile) {
  mtfn::test::TempDir tmp;
  for (const JsonInput& in : everyJsonInput()) {
    const std::string p = tmp.file("base.json");
    in.writeValid(p);
    std::string text;
    {
      std::ifstream f(p, std::ios::binary);
      std::stringstream s;
      s << f.rdbuf();
      text = s.str();
    }
    for (const double cut : {0.0, 0.1, 0.5, 0.9}) {
      SCOPED_TRACE(in.name + " cut at " + std::to_string(cut));
      save(p, text.substr(0, static_cast<size_t>(cut * text.size())));
      expectInputError([&] { in.read(p); }, p, "not valid JSON");
    }
    save(p, std::string("\x00\xff\xfe garbage", 11));
    expectInputError([&] { in.read(p); }, p, "not valid JSON");
    save(p, "[1, 2, 3]");
    try {
      in.read(p);
      ADD_FAILURE() << in.name << ": an array accepted";
    } catch (const InputError& e) { EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what(); }
    fs::remove(p);
    expectInputError([&] { in.read(p); }, p, "cannot open");
  }
}

// The JSON read by the CLI's commands themselves: the tool pose of `mtfn roadmap` and the
// session truth of `mtfn navigate --truth`. Exit 2 naming the file and the field.
TEST(FailureJson, CommandJsonInputsGiveExitCode2NamingFileAndField) {
  mtfn::test::TempDir tmp;
  const std::string ct = tmp.file("ct.nrrd"), caseDir = tmp.file("case");
  ASSERT_EQ(mtfn::test::runCli("phantom torso --size 46 35 50 --spacing 6.4 6.4 8 -o " + ct).exitCode, 0);
  const auto sim = mtfn::test::runCli("simulate --ct " + ct + " --out " + caseDir +
                                      " --width 128 --height 128 --pixel-spacing 2.4 --photons 2000");
  ASSERT_EQ(sim.exitCode, 0) << sim.err;
  const std::string pose = tmp.file("pose.json"), cal = tmp.file("TrackerToFG.json");
  RegistrationResult r;
  r.method = RegistrationMethod::Pose;
  r.FGToSource = somePose();
  writeResult(r, pose);
  TrackerCalibrationRecord c;
  c.date = "2026-01-01T00:00:00Z";
  writeTrackerCalibration(c, cal);

  Mat4 scaled = somePose();
  scaled.topLeftCorner<3, 3>() *= 2;
  const std::string tool = tmp.file("needle.json");
  for (const std::string& m : {matrixText(scaled), std::string("[[1,0,0,1e999],[0,1,0,0],[0,0,1,0],[0,0,0,1]]")}) {
    save(tool, "{\"NeedleToTracker\": " + m + "}");
    const auto res = mtfn::test::runCli("roadmap " + caseDir + " --pose " + pose + " --calibration " + cal +
                                        " --tool-pose " + tool + " -o " + tmp.file("overlay.png"));
    EXPECT_EQ(res.exitCode, 2) << res.err;
    EXPECT_NE(res.err.find(tool), std::string::npos) << res.err;
    EXPECT_TRUE(res.err.find("NeedleToTracker") != std::string::npos || res.err.find("line 1") != std::string::npos)
        << res.err;
    EXPECT_FALSE(fs::exists(tmp.file("overlay.png")));
  }

  // navigate reads its inputs before it connects: no server is needed to see them refused.
  json session = {
      {"format", "mtfn-session/1"},
      {"TrackerToFG", json::parse(matrixText(somePose()))},
      {"PatientToFG", json::parse(matrixText(somePose()))},
      {"needle", {{"entry_ct_mm", {0, 0, 0}}, {"target_ct_mm", {1, 1, 1}}, {"insert_start_s", 1}, {"insert_end_s", 5}}},
      {"first_timestamp", 0},
      {"shots", json::array({{{"timestamp", 1},
                              {"FGToSource", json::parse(matrixText(somePose()))},
                              {"PatientToSource", json::parse(matrixText(somePose()))}}})}};
  const std::string truth = tmp.file("session.json");
  struct Bad {
    std::string at, raw, field;
  };
  for (const Bad& b : {Bad{"/TrackerToFG", matrixText(scaled), "TrackerToFG"},
                       Bad{"/shots/0/FGToSource", "[[1,0,0,0],[0,1,0,0],[0,0,0,0],[0,0,0,1]]", "FGToSource"},
                       Bad{"/needle/insert_end_s", "1e999", "line "}, Bad{"/first_timestamp", "NaN", "line "}}) {
    SCOPED_TRACE(b.at);
    save(truth, withRaw(session, b.at, b.raw));
    const auto res =
        mtfn::test::runCli("navigate --port 1 --frame " + caseDir + "/frame.json --calibration " + cal + " --carm " +
                           caseDir + "/carm.json --truth " + truth + " --duration 1 --out " + tmp.file("nav"));
    EXPECT_EQ(res.exitCode, 2) << res.err;
    EXPECT_NE(res.err.find(truth), std::string::npos) << res.err;
    EXPECT_NE(res.err.find(b.field), std::string::npos) << res.err;
  }
}

} // namespace
