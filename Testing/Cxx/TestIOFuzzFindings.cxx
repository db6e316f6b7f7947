// Inputs the fuzz targets (Testing/Fuzz, Docs/Reliability.md) found, each now an InputError
// naming what is wrong (or, for the experiments' CSV, a line that does not parse). Before the
// fixes: an exception of another type, undefined behaviour (a double out of int's range cast
// to int, seen by UBSan), a huge allocation, or a C-arm with no detector size.
#include "Core/Error.h"
#include "Evaluation/RegistrationStudy.h"
#include "IO/CaseIO.h"
#include "IO/MonitorLayoutIO.h"
#include "IO/PlusSequence.h"
#include "IO/XRayDicom.h"

#include <gtest/gtest.h>

#include <sstream>
#include <vector>

using namespace mtfn;

namespace {

/// The message of the InputError `parse` throws ("" when it throws none).
template <class F>
std::string inputError(F&& parse) {
  try {
    parse();
  } catch (const InputError& e) { return e.what(); }
  return "";
}

std::string plusHeader(const std::string& dimSize, const std::string& frames) {
  return "ObjectType = Image\nNDims = 3\nDimSize = " + dimSize + "\n" + frames + "ElementDataFile = LOCAL\n";
}

/// A line of the experiments' CSV with one field replaced.
std::string studyLineWith(size_t column, const std::string& value) {
  StudyRow r;
  r.c.experiment = "angles";
  r.c.ct = "torso";
  r.method = RegistrationMethod::Ours;
  r.status = RegistrationStatus::Ok;
  std::vector<std::string> fields;
  std::stringstream s(studyCsvLine(r));
  for (std::string f; std::getline(s, f, ',');) fields.push_back(f);
  fields.resize(43); // the last columns are empty for this row
  fields.at(column) = value;
  std::string line;
  for (size_t i = 0; i < fields.size(); ++i) line += (i ? "," : "") + fields[i];
  return line;
}

} // namespace

TEST(IOFuzzFindings, JsonNumberBeyondDoubleIsAnInputErrorNamingTheFile) {
  // nlohmann/json reports "1e400" as out_of_range, which readJson let through.
  std::istringstream in(R"({"image_size": [10, 10], "pixel_spacing": [0.3, 0.3], "sid": 1e400})");
  const std::string e = inputError([&] { readCArm(in, "carm.json"); });
  EXPECT_NE(e.find("carm.json"), std::string::npos) << e;
  EXPECT_NE(e.find("not valid JSON"), std::string::npos) << e;
}

TEST(IOFuzzFindings, PlusDimSizeBeyondIntIsAnInputError) {
  std::istringstream in(plusHeader("0 0 2.2e68", "Seq_Frame0000_Timestamp = 1\n"));
  const std::string e = inputError([&] { readPlusSequence(in, "seq.mha"); });
  EXPECT_NE(e.find("line 3"), std::string::npos) << e;
  EXPECT_NE(e.find("DimSize"), std::string::npos) << e;
}

TEST(IOFuzzFindings, PlusDimSizeFarBeyondTheFramesPresentFailsBeforeAllocating) {
  // Two billion frames declared, one present: the per-frame arrays were allocated first.
  std::istringstream in(plusHeader("0 0 2000000000", "Seq_Frame0000_Timestamp = 1\n"));
  const std::string e = inputError([&] { readPlusSequence(in, "seq.mha"); });
  EXPECT_NE(e.find("frame 1 is missing"), std::string::npos) << e;
}

TEST(IOFuzzFindings, PlusFrameNumberBeyondIntIsAnInputError) {
  std::istringstream in(plusHeader("0 0 1", "Seq_Frame0000_Timestamp = 1\nSeq_Frame99999999999_Timestamp = 2\n"));
  const std::string e = inputError([&] { readPlusSequence(in, "seq.mha"); });
  EXPECT_NE(e.find("Seq_Frame99999999999_Timestamp"), std::string::npos) << e;
  EXPECT_NE(e.find("too large"), std::string::npos) << e;
}

TEST(IOFuzzFindings, DicomWithoutColumnsOrRowsGivesNoCArm) {
  const std::map<std::string, std::string> tags = {{"0018|1110", "1000"}, {"0018|1164", "0.3\\0.3"}};
  for (const auto& [columns, rows] : {std::pair{0, 512}, std::pair{512, 0}, std::pair{-3, 512}}) {
    const XRayDicomGeometry g = xrayGeometryFromTags(columns, rows, 1, tags, "x.dcm");
    const std::string e = inputError([&] { carmFromDicom(g, {}, "x.dcm"); });
    EXPECT_NE(e.find("Columns (0028,0011)"), std::string::npos) << columns << "x" << rows << ": " << e;
  }
  // The oracle's other side: the same tags with a size give the C-arm.
  const CArmSpec c = carmFromDicom(xrayGeometryFromTags(512, 400, 1, tags, "x.dcm"), {}, "x.dcm");
  EXPECT_EQ(c.width, 512);
  EXPECT_EQ(c.height, 400);
}

TEST(IOFuzzFindings, StudyCsvLineWithOutOfRangeIntegersOrSeedDoesNotParse) {
  ASSERT_TRUE(parseStudyCsvLine(studyLineWith(24, "1017")));         // width_px: the line itself parses
  EXPECT_FALSE(parseStudyCsvLine(studyLineWith(24, "1.01889e+76"))); // width_px
  EXPECT_FALSE(parseStudyCsvLine(studyLineWith(29, "1e300")));       // n_targets
  EXPECT_FALSE(parseStudyCsvLine(studyLineWith(40, "-9e99")));       // evaluations
  EXPECT_FALSE(parseStudyCsvLine(studyLineWith(24, "nan")));         // width_px
  EXPECT_FALSE(parseStudyCsvLine(studyLineWith(22, "123456789012345678901234567890"))); // seed: std::stoull threw
}

TEST(IOFuzzFindings, JsonIntegersBeyondIntAreRefusedNotWrapped) {
  // Found while writing the CArm target's checks: get<int>() wrapped 3000000000 to a negative
  // width, and an id of 4294967297 became 1.
  std::istringstream carm(R"({"image_size": [3000000000, 10], "pixel_spacing": [0.3, 0.3], "sid": 1000,
                             "intensity": "line_integral"})");
  EXPECT_NE(inputError([&] { readCArm(carm, "carm.json"); }).find("image_size"), std::string::npos);
  std::istringstream frame(
      R"({"fiducials": [{"id": 4294967297, "layer": "top", "center": [0, 0, 0], "diameter": 4}]})");
  EXPECT_NE(inputError([&] { readFrame(frame, "frame.json"); }).find("fiducials[0].id"), std::string::npos);
  std::istringstream result(R"({"method": "ours", "status": "ok", "evaluations": -3000000000})");
  EXPECT_NE(inputError([&] { readResult(result, "result.json"); }).find("evaluations"), std::string::npos);
  // The largest int is within int but no detector (the side is bounded at 65536 px, which
  // still reads).
  std::istringstream intMax(R"({"image_size": [2147483647, 1], "pixel_spacing": [0.3, 0.3], "sid": 1000,
                               "intensity": "line_integral"})");
  EXPECT_NE(inputError([&] { readCArm(intMax, "carm.json"); }).find("image_size"), std::string::npos);
  std::istringstream big(R"({"image_size": [65536, 1], "pixel_spacing": [0.3, 0.3], "sid": 1000,
                            "intensity": "line_integral"})");
  EXPECT_EQ(readCArm(big, "carm.json").width, 65536);
}

// MonitorLayout, after 2.6 million runs: a field's pattern with a repetition count of 36
// digits ("[0-9]{2,123488...}") overflowed a signed long inside libstdc++'s regex compiler
// (UBSan). Counts beyond 4 digits and patterns beyond 256 characters are refused, naming the
// field; the largest allowed count still compiles and reads.
TEST(IOFuzzFindings, MonitorLayoutPatternWithAHugeRepetitionCountIsRefused) {
  const auto layout = [](const std::string& pattern) {
    return R"({"format": "mtfn-monitor-layout/1", "name": "fuzz", "fields": [
      {"name": "sid", "kind": "sid", "region": [0.72, 0.10, 0.26, 0.05], "unit": "cm"},
      {"name": "zooma", "region": [0.72, 0.40, 0.26, 0.05], "pattern": ")" +
           pattern + R"("}]})";
  };
  for (const std::string& bad : std::vector<std::string>{"([0-9]{2,123488888888888888888888888888888888,8888}) kV",
                                                         "([0-9]{99999}) kV", "(" + std::string(300, 'a') + ")"}) {
    std::istringstream in(layout(bad));
    const std::string e = inputError([&] { readMonitorLayout(in, "layout.json"); });
    EXPECT_NE(e.find("fields[1] ('zooma').pattern"), std::string::npos) << bad << ": " << e;
  }
  std::istringstream fine(layout("([0-9]{2,9999}) kV \\\\{123456\\\\}"));
  const MonitorLayout l = readMonitorLayout(fine, "layout.json");
  EXPECT_EQ(l.fields.at(1).pattern, "([0-9]{2,9999}) kV \\{123456\\}");
}
