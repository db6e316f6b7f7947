// The experiments' CSV store (IO/StudyCsv.h): rows appended come back on reopening, a torn
// last line is set aside and its row run again, a foreign header is refused.
#include "Core/Error.h"
#include "IO/StudyCsv.h"
#include "TestSupport.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

using namespace mtfn;
namespace fs = std::filesystem;

namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

StudyRow row(double primaryDeg, const std::string& method) {
  StudyRow r;
  r.c.experiment = "lao-rao";
  r.c.ct = "phantom";
  r.c.scenario.primaryDeg = primaryDeg;
  r.c.scenario.seed = 3;
  r.method = parseMethod(method);
  r.status = RegistrationStatus::Ok;
  r.mPD = 0.25 + primaryDeg;
  r.success = true;
  r.seconds = 1.5;
  return r;
}

} // namespace

TEST(IOStudyCsv, AppendedRowsComeBackOnReopening) {
  test::TempDir tmp;
  const std::string path = tmp.file("rows.csv");
  {
    StudyCsv csv(path);
    EXPECT_EQ(slurp(path), studyCsvHeader() + "\n") << "a new store is its header";
    csv.append(row(0, "ours"));
    csv.append(row(15, "naive"));
    EXPECT_TRUE(csv.done(row(15, "naive").c, RegistrationMethod::Naive));
  }
  EXPECT_EQ(slurp(path),
            studyCsvHeader() + "\n" + studyCsvLine(row(0, "ours")) + "\n" + studyCsvLine(row(15, "naive")) + "\n");
  std::vector<std::string> notes;
  const StudyCsv again(path, "--csv " + path, [&](const std::string& m) { notes.push_back(m); });
  ASSERT_EQ(again.rows().size(), 2u);
  EXPECT_EQ(again.rows()[1].method, RegistrationMethod::Naive);
  EXPECT_DOUBLE_EQ(*again.rows()[1].mPD, 15.25);
  EXPECT_TRUE(again.done(row(0, "ours").c, RegistrationMethod::Ours));
  EXPECT_FALSE(again.done(row(0, "ours").c, RegistrationMethod::Naive)) << "the method is part of the key";
  EXPECT_FALSE(again.done(row(30, "ours").c, RegistrationMethod::Ours));
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_EQ(notes[0], "--csv " + path + ": 2 rows already done");
}

TEST(IOStudyCsv, TornLastLineIsSetAsideAndItsRowRedone) {
  test::TempDir tmp;
  const std::string path = tmp.file("rows.csv");
  const std::string first = studyCsvLine(row(0, "ours")), second = studyCsvLine(row(15, "ours"));
  const std::string torn = second.substr(0, second.size() - 3); // a crash mid write(): no newline
  std::ofstream(path, std::ios::binary) << studyCsvHeader() << "\n" << first << "\n" << torn;
  std::vector<std::string> notes;
  StudyCsv csv(path, "", [&](const std::string& m) { notes.push_back(m); });
  ASSERT_EQ(csv.rows().size(), 1u);
  EXPECT_FALSE(csv.done(row(15, "ours").c, RegistrationMethod::Ours));
  EXPECT_EQ(slurp(path), studyCsvHeader() + "\n" + first + "\n") << "the file is one row per line again";
  EXPECT_EQ(slurp(path + ".unparsed"), torn + "\n") << "the torn line is kept, not lost";
  ASSERT_FALSE(notes.empty());
  EXPECT_NE(notes[0].find("line 3 is half-written"), std::string::npos) << notes[0];
  csv.append(row(15, "ours"));
  EXPECT_EQ(slurp(path), studyCsvHeader() + "\n" + first + "\n" + second + "\n");
}

TEST(IOStudyCsv, CorrectionComesFromTheOursRowOfTheseCases) {
  StudyCsv csv(""); // in memory only
  StudyRow naive = row(0, "naive"), ours = row(0, "ours"), other = row(15, "ours");
  Mat4 T = Mat4::Identity();
  T(0, 3) = 1.0 / 3;
  naive.correction = other.correction = Mat4::Identity();
  ours.correction = T;
  csv.append(naive);
  csv.append(other);
  EXPECT_FALSE(csv.correction({ours.c})) << "only an 'ours' row of one of the cases counts";
  csv.append(ours);
  const auto c = csv.correction({ours.c});
  ASSERT_TRUE(c);
  EXPECT_EQ(c->first, T);
  EXPECT_EQ(c->second, ours.c.key());
}

TEST(IOStudyCsv, ForeignHeaderAndMissingFolderAreInputErrors) {
  test::TempDir tmp;
  const std::string path = tmp.file("other.csv");
  std::ofstream(path) << "a,b,c\n1,2,3\n";
  try {
    StudyCsv csv(path, "--csv " + path);
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("header"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("--csv " + path), std::string::npos) << e.what();
  }
  EXPECT_EQ(slurp(path), "a,b,c\n1,2,3\n") << "another file is left as it was";
  EXPECT_THROW(StudyCsv(tmp.file("no/such/folder/rows.csv")), InputError);
}
