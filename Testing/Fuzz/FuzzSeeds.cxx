// Writes the generated part of the fuzz targets' seed corpora (Docs/Reliability.md) into
// OUT/<target>/: files of every format as the project's own writers and encoders produce
// them (so the seeds follow the formats as they change), and, when the real data beside the
// project is there (SHARED: ../shared/data), the text headers of its Plus recordings (cut
// to their first frames) and the geometry tags of its X-ray DICOM files. Nothing of the
// shared data is written anywhere but OUT (the build tree).
//   mtfnFuzzSeeds OUT [SHARED]
#include "Evaluation/RegistrationStudy.h"
#include "IO/CalibrationFiles.h"
#include "IO/CaseIO.h"
#include "IO/MonitorLayoutIO.h"
#include "IO/PlusSequence.h"
#include "IO/PoseCsv.h"
#include "IO/XRayDicomBridge.h"
#include "OpenIGTLink/MessageContent.h"
#include "OpenIGTLink/MessageFraming.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

namespace fs = std::filesystem;
using namespace mtfn;

namespace {

fs::path dir(const fs::path& out, const std::string& target) {
  fs::create_directories(out / target);
  return out / target;
}

void writeBytes(const fs::path& p, const std::vector<uint8_t>& v) {
  std::ofstream o(p, std::ios::binary);
  o.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size()));
}

void writeText(const fs::path& p, const std::string& s) { std::ofstream(p, std::ios::binary) << s; }

Mat4 pose(double a, double x, double y, double z) {
  Mat4 T = Mat4::Identity();
  T.topLeftCorner<3, 3>() = Eigen::AngleAxisd(a, Vec3(0.3, -0.5, 0.8).normalized()).toRotationMatrix();
  T.topRightCorner<3, 1>() = Vec3(x, y, z);
  return T;
}

void igtl(const fs::path& out) {
  using namespace igtlink;
  const fs::path d = dir(out, "igtl");
  ImageContent im;
  im.size[0] = im.subvolumeSize[0] = 4;
  im.size[1] = im.subvolumeSize[1] = 3;
  im.size[2] = im.subvolumeSize[2] = 1;
  im.spacing = Vec3(0.3, 0.3, 1);
  im.pixels = cv::Mat(3, 4, CV_8U, cv::Scalar(7));
  ImageContent im16 = im;
  im16.scalarType = 5;
  im16.pixels = cv::Mat(3, 4, CV_16U, cv::Scalar(700));
  const std::vector<OutgoingMessage> messages = {
      {"TRANSFORM", "StylusToTracker", timestampFromSeconds(12.5), encodeTransform(pose(0.4, 10, -20, 300)), {}, 0},
      {"POSITION", "NeedleToTracker", 0, encodePosition(pose(-0.2, 1, 2, 3)), {}, 0},
      {"QTRANS", "NeedleToTracker", 0, encodePosition(pose(0.9, 4, 5, 6)), {}, 0},
      {"IMAGE", "Image_Reference", timestampFromSeconds(3), encodeImage(im), {}, 0},
      {"IMAGE", "Image_Reference", 0, encodeImage(im16), {}, 0},
      {"TDATA",
       "Tracker",
       0,
       encodeTrackingData({{"StylusToTracker", 2, pose(0.1, 1, 1, 1)}, {"Ref", 2, Mat4::Identity()}}),
       {},
       0},
      {"STATUS", "Device", 0, encodeStatus({1, 0, "", "ok"}), {}, 0},
      {"STATUS", "Device", 0, encodeStatus({13, -5, "DISCONNECTED", "tool out of view"}), {}, 0},
      {"STRING", "Text", 0, encodeString({3, "SID 100 cm"}), {}, 0},
      {"GET_STATUS", "", 0, {}, {}, 0},
  };
  std::vector<uint8_t> stream;
  int i = 0;
  for (OutgoingMessage m : messages) {
    for (uint16_t version : {uint16_t(1), uint16_t(2)}) {
      if (version == 2) {
        m.metadata = {{"TransformStatus", {kEncodingUsAscii, i % 2 ? "OK" : "MISSING"}},
                      {"Note", {kEncodingUsAscii, "x"}}};
        m.messageId = static_cast<uint32_t>(i);
      }
      const std::vector<uint8_t> bytes = encodeMessage(m, version);
      writeBytes(d / (m.type + "_" + std::to_string(i) + "_v" + std::to_string(version) + ".bin"), bytes);
      stream.insert(stream.end(), bytes.begin(), bytes.end());
    }
    ++i;
  }
  writeBytes(d / "stream_all.bin", stream);
}

void caseFiles(const fs::path& out) {
  CArmSpec c;
  c.width = 1017;
  c.height = 1017;
  c.pixelSpacing = Vec2(0.29, 0.29);
  c.sid = 1000;
  c.sod = 700;
  c.intensity = CArmSpec::Intensity::LineIntegral;
  writeCArm(c, (dir(out, "carm") / "line_integral.json").string());
  c.intensity = CArmSpec::Intensity::Display;
  c.polarity = CArmSpec::Polarity::AttenuatingBright;
  c.i0 = 4000;
  c.principalPoint = Vec2(500, 510);
  c.angles = CArmSpec::Angles{30, -15};
  c.flip = CArmSpec::Flip::Rot180;
  writeCArm(c, (dir(out, "carm") / "display.json").string());

  FrameDefinition f;
  f.name = "seed";
  f.layerGap = 20;
  f.fiducials = {{1, Fiducial::Layer::Top, Vec3(0, 0, 0), 4}, {2, Fiducial::Layer::Bottom, Vec3(10, 5, -20), 3}};
  f.plates.push_back({Vec3(0, 0, -5), Vec3(200, 200, 10), 120, "acrylic"});
  writeFrame(f, (dir(out, "frame") / "frame.json").string());

  PyramidDefinition p;
  p.spheres = {{1, 0, Vec3(0, 0, 0), 5}, {2, 1, Vec3(10, 0, 10), 5}};
  p.steps.push_back({Vec3(0, 0, 0), Vec3(50, 50, 10)});
  writePyramid(p, (dir(out, "pyramid") / "pyramid.json").string());

  const fs::path d = dir(out, "pose");
  writeInitPose(pose(0.2, 1, 2, 3), (d / "init.json").string());
  writeCorrection(pose(0.1, -1, 0, 2), "case_ap/result.json", (d / "correction.json").string());
  writeTruth({pose(0.5, 0, 0, 800), pose(-0.3, 20, 10, 700)}, (d / "truth.json").string());

  RegistrationResult r;
  r.method = RegistrationMethod::Ours;
  r.status = RegistrationStatus::Flagged;
  r.flags = {"few_fiducials"};
  r.FGToSource = pose(0.5, 0, 0, 800);
  r.PatientToSource = pose(-0.3, 20, 10, 700);
  Mat34 P = Mat34::Zero();
  P(0, 0) = P(1, 1) = 1000;
  P(2, 2) = 1;
  r.P = P;
  r.fiducialsUsed = {1, 2, 3, 4, 5, 6};
  r.reprojectionRmsPx = 0.4;
  r.similarityCost = -0.8;
  r.evaluations = 1200;
  r.seconds = {{"cmaes", 3.5}, {"bobyqa", 1.25}};
  writeResult(r, (dir(out, "result") / "result.json").string());

  writeTargets({Vec3(1, 2, 3), Vec3(-4.5, 6e2, 7e-3)}, (dir(out, "targets") / "targets.csv").string());
}

void trackerFiles(const fs::path& out) {
  PoseTable t;
  t.poses = {pose(0.1, 1, 2, 3), pose(0.2, 4, 5, 6)};
  writePoseCsv(t, (dir(out, "posecsv") / "poses.csv").string());
  t.timestamps = {0.5, 0.55};
  writePoseCsv(t, (dir(out, "posecsv") / "timed.csv").string());

  PlusSequence s;
  s.frameCount = 3;
  s.timestamps = {0, 0.066, 0.133};
  PlusTransformTrack track;
  track.matrices = {pose(0.1, 1, 2, 3), pose(0.2, 1, 2, 4), Mat4::Identity()};
  track.status = {"OK", "INVALID", "ABSENT"};
  s.transforms["StylusToTracker"] = track;
  track.status = {"OK", "OK", "OK"};
  s.transforms["ReferenceToTracker"] = track;
  writePlusSequence(s, (dir(out, "plus") / "tracker.igs.mha").string());

  TrackerCalibrationRecord tc;
  tc.trackerToFG = pose(0.7, 100, -50, 20);
  tc.date = "2024-05-17T09:41:07Z";
  tc.inputs = {{"ct", "pyramid_ct.nrrd"}, {"points", "tips.csv"}};
  tc.freMm = 0.4;
  tc.treLooMm = 0.6;
  tc.flags = {"few_points"};
  tc.points.push_back({1, Vec3(1, 2, 3), Vec3(4, 5, 6), 0.1, 0.2});
  writeTrackerCalibration(tc, (dir(out, "trackercalibration") / "TrackerToFG.json").string());

  ToolCalibrationRecord tool;
  tool.tipToTool = pose(0, 0, 0, 150);
  tool.pivotInTrackerMm = Vec3(10, 20, 30);
  tool.posesUsed = 200;
  tool.date = "2024-05-17T09:41:07Z";
  tool.inputs = {{"input", "pivot.igs.mha"}};
  tool.flags = {"many_outliers"};
  writeToolCalibration(tool, (dir(out, "toolcalibration") / "StylusTipToStylus.json").string());

  MonitorLayout l;
  l.name = "seed";
  l.fluoroRegion = NormalizedRect{0.1, 0.1, 0.6, 0.8};
  MonitorField sid;
  sid.name = "sid";
  sid.kind = MonitorFieldKind::Sid;
  sid.region = {0.75, 0.1, 0.2, 0.05};
  sid.pattern = "SID ([0-9.]+) ?(CM|MM)?";
  sid.unit = "cm";
  sid.min = 600;
  sid.max = 1300;
  l.fields.push_back(sid);
  MonitorField primary;
  primary.name = "primary";
  primary.kind = MonitorFieldKind::Primary;
  primary.region = {0.75, 0.2, 0.2, 0.05};
  l.fields.push_back(primary);
  writeMonitorLayout(l, (dir(out, "layout") / "layout.json").string());

  StudyRow row;
  row.c.experiment = "angles";
  row.c.ct = "torso";
  row.method = RegistrationMethod::Ours;
  row.status = RegistrationStatus::Ok;
  row.flags = {"a", "b"};
  row.mTRE = 0.25;
  row.success = true;
  row.evaluations = 900;
  row.correction = pose(0.05, 1, 2, 3);
  writeText(dir(out, "study") / "study.csv", studyCsvHeader() + "\n" + studyCsvLine(row) + "\n");
}

/// The header of a real Plus recording, up to ElementDataFile, with its first `keep` frames.
void plusHeader(const fs::path& file, const fs::path& outFile, int keep) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream o;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("DimSize", 0) == 0) {
      std::istringstream s(line.substr(line.find('=') + 1));
      std::vector<long> dims;
      for (long x; s >> x;) dims.push_back(x);
      if (!dims.empty() && dims.back() > keep) dims.back() = keep;
      o << "DimSize =";
      for (long x : dims) o << ' ' << x;
      o << '\n';
      continue;
    }
    if (line.rfind("Seq_Frame", 0) == 0 && std::atoi(line.c_str() + 9) >= keep) continue;
    o << line << '\n';
    if (line.rfind("ElementDataFile", 0) == 0) break;
  }
  writeText(outFile, o.str());
}

void sharedData(const fs::path& out, const fs::path& shared) {
  if (fs::is_directory(shared / "plus"))
    for (const auto& e : fs::directory_iterator(shared / "plus"))
      if (e.path().extension() == ".mha")
        plusHeader(e.path(), dir(out, "plus") / ("real_" + e.path().stem().string()), 6);
  if (!fs::is_directory(shared / "xray")) return;
  const std::vector<std::string> keys = {"0018|1110", "0018|1111", "0018|1164", "0028|0030", "0018|1510",
                                         "0018|1511", "0018|1162", "0018|1114", "0018|1520", "0018|1521",
                                         "0008|0060", "0028|0004", "0002|0010"};
  for (const auto& e : fs::directory_iterator(shared / "xray")) {
    if (e.path().extension() != ".dcm") continue;
    try {
      const itkbridge::XRayDicomRaw raw = itkbridge::readXRayDicomFile(e.path().string(), 0, keys);
      std::ostringstream o;
      o << raw.columns << ' ' << raw.rows << ' ' << raw.frames << '\n';
      for (const auto& [k, v] : raw.tags) o << k << '=' << v << '\n';
      writeText(dir(out, "dicom") / ("real_" + e.path().stem().string() + ".txt"), o.str());
    } catch (const std::exception& x) { std::cerr << e.path() << ": " << x.what() << " (no seed)\n"; }
  }
}

} // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "usage: mtfnFuzzSeeds OUT [SHARED_DATA]\n";
    return 1;
  }
  const fs::path out = argv[1];
  igtl(out);
  caseFiles(out);
  trackerFiles(out);
  if (argc > 2) sharedData(out, argv[2]);
  return 0;
}
