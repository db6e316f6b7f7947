// IO/PlusSequenceRecorder: a stream recorded as it arrives reads back, message for message,
// with the project's readers and with ITK's MetaImage reader (independent of ours).
#include <gtest/gtest.h>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include "Core/Error.h"
#include "IO/PlusSequenceImages.h"
#include "IO/PlusSequenceRecorder.h"
#include "IO/VolumeIO.h"
#include "TestSupport.h"

using namespace mtfn;
namespace fs = std::filesystem;

namespace {

cv::Mat frameImage(int k) {
  cv::Mat m(6, 8, CV_8UC1);
  for (int i = 0; i < 48; ++i) m.at<uint8_t>(i / 8, i % 8) = uint8_t(7 * k + 3 * i + 1);
  return m;
}

} // namespace

TEST(IOPlusSequenceRecorder, InterleavedStreamReadsBackFrameByFrame) {
  test::TempDir dir;
  const std::string path = dir.file("rec.igs.mha");
  // Transforms at 40 Hz (two tools), images at 10 Hz on their own timestamps, sent a little
  // out of order (each image after the next transform), as a client receives them.
  std::map<double, std::map<std::string, Mat4>> sentT;
  std::map<double, int> sentImage;
  {
    PlusSequenceRecorder rec(path, 4);
    for (int i = 0; i < 40; ++i) {
      const double t = 10 + 0.025 * i;
      const Mat4 a = makeTranslation(Vec3(i, -i, 0.5 * i));
      const Mat4 b = makeTranslation(Vec3(1, 2, i));
      rec.addTransform(t, "NeedleToTracker", a, i == 5 ? "MISSING" : "OK");
      rec.addTransform(t, "ReferenceToTracker", b, "");
      sentT[t] = {{"NeedleToTracker", a}, {"ReferenceToTracker", b}};
      if (i % 4 == 1) {
        const double ti = t - 0.0125; // between two tracker samples, sent after the later one
        rec.addImage(ti, frameImage(i), Vec3(0.3, 0.3, 1));
        sentImage[ti] = i;
      }
    }
    rec.addImage(11, cv::Mat(3, 3, CV_8UC1, cv::Scalar(9)), Vec3(1, 1, 1)); // another size: left out
    const PlusRecordingStats st = rec.finish();
    EXPECT_EQ(st.transforms, 80u);
    EXPECT_EQ(st.images, 10u);
    EXPECT_EQ(st.leftOut, 1u);
    EXPECT_EQ(st.late, 0u);
    EXPECT_EQ(st.frames, 50u);
  }
  EXPECT_FALSE(fs::exists(path + ".fields.partial"));
  EXPECT_FALSE(fs::exists(path + ".pixels.partial"));

  const PlusSequence seq = readPlusSequence(path);
  ASSERT_EQ(seq.frameCount, 50);
  PlusImageReader reader(path);
  ASSERT_EQ(reader.layout().width, 8);
  ASSERT_EQ(reader.layout().height, 6);
  EXPECT_NEAR(reader.layout().spacing[0], 0.3, 1e-12);
  const VolumeF itk = readVolume(path); // ITK inflates the same data on its own
  ASSERT_EQ(itk.size[2], 50);
  cv::Mat img;
  int images = 0;
  for (int f = 0; f < 50; ++f) {
    ASSERT_TRUE(reader.next(img));
    const double t = seq.timestamps[size_t(f)];
    if (f > 0) {
      EXPECT_GT(t, seq.timestamps[size_t(f) - 1]) << "frames in time order";
    }
    if (sentImage.count(t)) {
      ++images;
      EXPECT_TRUE(reader.layout().frameValid[size_t(f)]);
      const cv::Mat want = frameImage(sentImage.at(t));
      EXPECT_EQ(cv::norm(img, want, cv::NORM_INF), 0.0) << "frame " << f;
      for (int i = 0; i < 48; ++i) ASSERT_EQ(itk.at(i % 8, i / 8, f), float(want.at<uint8_t>(i / 8, i % 8)));
      for (const auto& [name, track] : seq.transforms) EXPECT_EQ(track.status[size_t(f)], "ABSENT");
    } else {
      ASSERT_TRUE(sentT.count(t)) << "a frame at " << t << " that was never sent";
      EXPECT_FALSE(reader.layout().frameValid[size_t(f)]);
      EXPECT_EQ(cv::countNonZero(img), 0);
      for (const auto& [name, m] : sentT.at(t)) {
        const PlusTransformTrack& track = seq.transforms.at(name);
        EXPECT_LT((track.matrices[size_t(f)] - m).norm(), 1e-12) << name << " frame " << f;
        const bool missing = name == "NeedleToTracker" && std::abs(t - 10.125) < 1e-9;
        EXPECT_EQ(track.status[size_t(f)], missing ? "MISSING" : "OK");
      }
    }
  }
  EXPECT_EQ(images, 10);
  EXPECT_FALSE(reader.next(img));
}

TEST(IOPlusSequenceRecorder, LateAndDuplicateMessagesAreKeptAndCounted) {
  test::TempDir dir;
  const std::string path = dir.file("late.igs.mha");
  PlusSequenceRecorder rec(path, 2);
  for (int i = 0; i < 5; ++i) rec.addTransform(i, "ToolToTracker", makeTranslation(Vec3(i, 0, 0)), "OK");
  rec.addTransform(4, "ToolToTracker", makeTranslation(Vec3(44, 0, 0)), "OK");   // same time: newer kept
  rec.addTransform(0.5, "ToolToTracker", makeTranslation(Vec3(-1, 0, 0)), "OK"); // older than written frames
  const PlusRecordingStats st = rec.finish();
  EXPECT_EQ(st.late, 1u);
  EXPECT_EQ(st.duplicates, 1u);
  EXPECT_EQ(st.transforms, 6u);
  const PlusSequence seq = readPlusSequence(path);
  ASSERT_EQ(seq.frameCount, 6);
  std::map<double, double> x;
  for (int f = 0; f < 6; ++f)
    x[seq.timestamps[size_t(f)]] = seq.transforms.at("ToolToTracker").matrices[size_t(f)](0, 3);
  EXPECT_EQ(x.at(0.5), -1.0);
  EXPECT_EQ(x.at(4), 44.0);
  EXPECT_EQ(x.at(2), 2.0);
  EXPECT_FALSE(PlusImageReader(path).layout().hasImages()); // tracker only
}

TEST(IOPlusSequenceRecorder, UnfinishedRecordingLeavesItsDataOnDisk) {
  test::TempDir dir;
  const std::string path = dir.file("crash.igs.mha");
  {
    PlusSequenceRecorder rec(path);
    for (int i = 0; i < 30; ++i) {
      rec.addTransform(i, "ToolToTracker", makeTranslation(Vec3(i, 0, 0)), "OK");
      rec.addImage(i, frameImage(i), Vec3(1, 1, 1));
    }
  } // no finish(): a process stopped mid-recording
  EXPECT_FALSE(fs::exists(path)) << "an unfinished recording must not look complete";
  ASSERT_TRUE(fs::exists(path + ".fields.partial"));
  ASSERT_TRUE(fs::exists(path + ".pixels.partial"));
  std::ifstream in(path + ".fields.partial");
  const std::string fields((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(fields.find("Seq_Frame0029_Timestamp = 29"), std::string::npos) << "every frame's fields are on disk";
  EXPECT_GT(fs::file_size(path + ".pixels.partial"), 0u);
}

TEST(IOPlusSequenceRecorder, UnwritableFolderIsAnError) {
  test::TempDir dir;
  try {
    PlusSequenceRecorder rec(dir.file("no/such/folder/rec.igs.mha"));
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no/such/folder/rec.igs.mha"), std::string::npos) << e.what();
  }
}
