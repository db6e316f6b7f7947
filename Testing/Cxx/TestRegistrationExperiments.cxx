// `mtfn experiment angles|sid|...` (the registration experiments) on a tiny grid: the CSV
// rows agree with an independent `mtfn evaluate` of the kept case folders, a second run
// resumes without registering anything, a half-written last line is redone, bad input is
// exit 2 with a message naming what is wrong. Also the CSV row format on its own.
#include "Evaluation/RegistrationStudy.h"
#include "TestSupport.h"

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

namespace mtfn {
namespace {

namespace fs = std::filesystem;
using test::runCli;

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> v;
  std::stringstream ss(text);
  for (std::string l; std::getline(ss, l);) v.push_back(l);
  return v;
}

/// Rows of a CSV written by the experiments, keyed "key\nmethod".
std::map<std::string, StudyRow> rowsOf(const std::string& csv) {
  std::map<std::string, StudyRow> m;
  const auto ls = lines(slurp(csv));
  EXPECT_FALSE(ls.empty());
  if (!ls.empty()) { EXPECT_EQ(ls[0], studyCsvHeader()); }
  for (size_t i = 1; i < ls.size(); ++i) {
    const auto r = parseStudyCsvLine(ls[i]);
    EXPECT_TRUE(r) << "line " << i + 1 << " does not parse: " << ls[i];
    if (r) m[r->c.key() + "\n" + methodName(r->method)] = *r;
  }
  return m;
}

TEST(RegistrationExperiments, CsvLineRoundTripsAndRejectsACutLine) {
  StudyRow r;
  r.c.experiment = "movement";
  r.c.ct = "phantom";
  r.c.sid = 1050;
  r.c.scenario.primaryDeg = -15;
  r.c.scenario.patientShift = Vec3(3.25, 0, -12.5);
  r.c.scenario.patientRotationDeg = Vec3(0.5, -1.25, 2);
  r.c.scenario.seed = 7;
  r.c.initBeforeMovement = true;
  r.c.reference = true;
  r.c.variant = "search=20x35;w=signal"; // has no column: it comes back from the key
  r.method = RegistrationMethod::Ours;
  r.status = RegistrationStatus::Flagged;
  r.flags = {"registration_suspect", "few_fiducials"};
  r.nTargets = 21;
  r.fiducialsUsed = 17;
  r.startMtre = 5.5;
  r.mPD = 0.123456789012;
  r.mTRE = 1.5;
  r.mRPD = 0.1;
  r.success = true;
  r.evaluations = 1234;
  r.seconds = 3.25;
  Mat4 T = Mat4::Identity();
  T.topRightCorner<3, 1>() = Vec3(1.0 / 3, -2, 170.125);
  r.correction = T;
  const std::string line = studyCsvLine(r);
  const auto back = parseStudyCsvLine(line);
  ASSERT_TRUE(back);
  EXPECT_EQ(studyCsvLine(*back), line);
  EXPECT_EQ(back->c.key(), r.c.key());
  EXPECT_EQ(back->c.variant, r.c.variant);
  EXPECT_NEAR(*back->mPD, *r.mPD, 1e-12);
  EXPECT_FALSE(back->startMpd);
  ASSERT_TRUE(back->correction);
  EXPECT_EQ(*back->correction, T); // 17 digits: the correction survives a resume bit for bit
  EXPECT_EQ(back->flags, r.flags);
  // A line cut short has too few fields (a cut inside the last field is caught by the
  // missing newline, which the CLI checks).
  for (size_t n : {line.size() / 4, line.size() / 2}) EXPECT_FALSE(parseStudyCsvLine(line.substr(0, n)));
  // A damaged digit in the scenario no longer matches the stored key.
  std::string bad = line;
  bad.replace(bad.find(",1050,"), 6, ",1051,");
  EXPECT_FALSE(parseStudyCsvLine(bad));
}

TEST(RegistrationExperiments, SummaryCountsFailuresAndAveragesSuccesses) {
  std::vector<StudyRow> rows(3);
  for (auto& r : rows) r.method = RegistrationMethod::Ours;
  rows[0].mPD = 0.5, rows[0].success = true, rows[0].mTRE = 1;
  rows[1].mPD = 1.5, rows[1].success = true, rows[1].mTRE = 3;
  rows[2].mPD = 9.0, rows[2].success = false; // a failure: in the rate and the median only
  const auto s = summarizeStudy(rows);
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s[0].n, 3);
  EXPECT_EQ(s[0].successes, 2);
  EXPECT_DOUBLE_EQ(s[0].mpdMean, 1.0);
  EXPECT_NEAR(s[0].mpdSd, std::sqrt(0.5), 1e-12);
  EXPECT_DOUBLE_EQ(s[0].mpdMedianAll, 1.5);
  EXPECT_DOUBLE_EQ(s[0].mtreMean, 2.0);
}

/// Two cases (AP = pose-only's reference, LAO 10) of a small phantom, ours + pose-only.
class RegistrationExperimentsCli : public ::testing::Test {
protected:
  test::TempDir tmp;
  std::string csv() const { return tmp.file("rows.csv"); }
  std::string args() const {
    return "experiment angles --ct phantom --phantom-size 92 70 100 --phantom-spacing 3.2 3.2 4 --axis lao-rao "
           "--range 0 10 10 --methods ours,pose-only --init-error-mm 4 --init-error-deg 2 --csv " +
           csv();
  }
};

TEST_F(RegistrationExperimentsCli, RowsMatchEvaluateAndResumeSkipsOrRedoes) {
  const auto r = runCli(args() + " --keep-cases " + tmp.file("cases"));
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.out.find("lao-rao on phantom"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("designated reference"), std::string::npos) << r.out;
  const auto rows = rowsOf(csv());
  ASSERT_EQ(rows.size(), 4u); // 2 cases x 2 methods

  // Each kept case: `mtfn evaluate` of its result equals the CSV row (an independent path:
  // case files read back, the metrics computed again by the evaluate command).
  int checked = 0;
  for (const auto& dir : fs::recursive_directory_iterator(tmp.file("cases"))) {
    if (dir.path().filename() != "study.json") continue;
    const auto study = nlohmann::json::parse(slurp(dir.path().string()));
    for (const std::string method : {"ours", "pose-only"}) {
      const auto it = rows.find(study.at("key").get<std::string>() + "\n" + method);
      ASSERT_NE(it, rows.end()) << study.at("key");
      const std::string result = (dir.path().parent_path() / ("result_" + method + ".json")).string();
      if (method == std::string("pose-only") && it->second.status == RegistrationStatus::Failed) {
        // No clean 'ours' result to take the correction from (the small phantom's PnP is
        // often flagged): the row says so and there is nothing to evaluate.
        EXPECT_EQ(it->second.flags, std::vector<std::string>{"no_correction"});
        EXPECT_FALSE(it->second.mPD);
        continue;
      }
      ASSERT_TRUE(fs::exists(result)) << result;
      const auto e = runCli("evaluate " + dir.path().parent_path().string() + " " + result);
      ASSERT_EQ(e.exitCode, 0) << e.err;
      const auto j = nlohmann::json::parse(e.out);
      const StudyRow& row = it->second;
      ASSERT_TRUE(row.mPD && row.mTRE && row.mRPD);
      EXPECT_NEAR(j.at("mPD_mm").get<double>(), *row.mPD, 1e-9 * (1 + *row.mPD));
      EXPECT_NEAR(j.at("mTRE_mm").get<double>(), *row.mTRE, 1e-9 * (1 + *row.mTRE));
      EXPECT_NEAR(j.at("mRPD_mm").get<double>(), *row.mRPD, 1e-9 * (1 + *row.mRPD));
      EXPECT_EQ(j.at("success").get<bool>(), *row.success);
      EXPECT_EQ(j.at("n_targets").get<int>(), row.nTargets);
      ++checked;
    }
    // The CT is linked (to the one phantom file of the run), never copied.
    EXPECT_TRUE(fs::is_symlink(dir.path().parent_path() / "ct.nrrd"));
  }
  EXPECT_GE(checked, 2); // at least both 'ours' rows
  // The reference's 'ours' row carries the correction that pose-only used.
  int withCorrection = 0;
  for (const auto& [k, row] : rows) withCorrection += row.correction ? 1 : 0;
  EXPECT_LE(withCorrection, 1);
  for (const auto& [k, row] : rows)
    if (row.method == RegistrationMethod::PoseOnly && row.status != RegistrationStatus::Failed) {
      EXPECT_EQ(withCorrection, 1);
    }

  // A second run registers nothing and leaves the CSV as it was.
  const std::string before = slurp(csv());
  const auto again = runCli(args());
  ASSERT_EQ(again.exitCode, 0) << again.err;
  EXPECT_EQ(slurp(csv()), before);
  EXPECT_NE(again.err.find("every row is in"), std::string::npos) << again.err;
  EXPECT_EQ(again.err.find("generated the torso phantom"), std::string::npos) << again.err;
  EXPECT_NE(again.out.find("4 rows"), std::string::npos) << again.out;

  // A half-written last line (an interrupted append) is dropped and its row redone, with
  // the same result (seeded, and pose-only's correction read back from the CSV).
  const auto ls = lines(before);
  const std::string lastKept = ls.back();
  {
    std::ofstream out(csv(), std::ios::binary | std::ios::trunc);
    out << before.substr(0, before.size() - lastKept.size() / 2 - 1); // cut mid-line, no newline
  }
  const auto redo = runCli(args());
  ASSERT_EQ(redo.exitCode, 0) << redo.err;
  EXPECT_NE(redo.err.find("half-written"), std::string::npos) << redo.err;
  // The cut line is set aside, not lost.
  EXPECT_EQ(slurp(csv() + ".unparsed"), lastKept.substr(0, lastKept.size() - lastKept.size() / 2) + "\n")
      << "the half line is kept in CSV.unparsed";
  const auto after = rowsOf(csv());
  ASSERT_EQ(after.size(), 4u);
  EXPECT_EQ(lines(slurp(csv())).size(), 5u);
  const auto last = parseStudyCsvLine(lastKept);
  ASSERT_TRUE(last);
  const StudyRow& redone = after.at(last->c.key() + "\n" + methodName(last->method));
  ASSERT_EQ(bool(redone.mPD), bool(last->mPD));
  if (last->mPD) { EXPECT_NEAR(*redone.mPD, *last->mPD, 1e-9); }
  EXPECT_EQ(redone.status, last->status);
}

TEST_F(RegistrationExperimentsCli, BadInputIsExitTwoNamingTheProblem) {
  auto expect2 = [](const std::string& a, const std::string& what) {
    const auto r = runCli(a);
    EXPECT_EQ(r.exitCode, 2) << a << "\n" << r.err;
    EXPECT_NE(r.err.find(what), std::string::npos) << a << "\n" << r.err;
  };
  expect2("experiment angles --ct " + tmp.file("no_such_ct.nrrd"), "no_such_ct.nrrd");
  expect2("experiment angles --range 10 0 5", "--range");
  expect2("experiment angles --range 0 10 0", "STEP");
  expect2("experiment angles --range -120 0 30", "--range");
  expect2("experiment angles --axis sideways", "--axis");
  expect2("experiment sid --range 500 800 100", "SOD");
  expect2("experiment angles --methods ours,magic", "magic");
  expect2("experiment movement --extent 30 -5", "--extent");
  expect2("experiment capture-range --max-error 20 200", "--max-error");
  expect2("experiment deepfluoro", "--ct");
  {
    std::ofstream out(csv());
    out << "a,b,c\n1,2,3\n";
  }
  expect2("experiment angles --csv " + csv(), "header");
}

} // namespace
} // namespace mtfn
