// mtfn calibrate-tracker: TrackerToFG (T_MT^FG) from a CT of the pyramid phantom on the
// mounting frame and the stylus tip on each pyramid sphere (Docs/Calibration.md).
#include "CommandSupport.h"

#include "Calibration/TrackerCalibration.h"
#include "Core/Error.h"
#include "IO/CalibrationFiles.h"
#include "IO/CaseIO.h"
#include "IO/PoseCsv.h"
#include "IO/VolumeIO.h"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <iostream>
#include <sstream>

namespace mtfn::cli {
namespace {

struct TrackerOptions {
  std::string ct, frameFile, pyramidFile, points, sequence, tip, tool = "StylusToTracker", out;
  std::vector<double> alHU, acetalHU;
  double distanceTolerance = 1.0, maxFre = 1.0;
  DwellOptions dwell;
  bool json = false;
};

std::string f3(double x) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(3);
  s << x;
  return s.str();
}

std::string abs(const std::string& p) { return std::filesystem::absolute(p).string(); }

std::vector<Vec3> stylusFromSequence(const TrackerOptions& o, const PyramidInFG& pyr) {
  const TrackedPoses tp = readTrackedPoses(o.sequence, o.tool);
  if (tp.table.timestamps.size() != tp.table.poses.size())
    throw InputError(o.sequence +
                     ": dwell detection needs timestamps (a Plus sequence, or a pose CSV with a "
                     "timestamp column)");
  const ToolCalibrationRecord tip = readToolCalibration(o.tip);
  const Vec3 r = tip.tipToTool.topRightCorner<3, 1>();
  log("read " + std::to_string(tp.table.poses.size()) + " valid " + o.tool + " poses" +
      (tp.skipped ? " (skipped " + std::to_string(tp.skipped) + " frames whose status is not OK)" : "") + "; tip " +
      tip.name + " = (" + f3(r.x()) + ", " + f3(r.y()) + ", " + f3(r.z()) + ") mm");
  const std::vector<Dwell> dwells = findDwells(tp.table.timestamps, tipPositions(tp.table.poses, r), o.dwell);
  std::ostringstream s;
  s << "found " << dwells.size() << " dwells:";
  for (const Dwell& d : dwells) s << " [" << f3(d.startS) << "-" << f3(d.endS) << " s, rms " << f3(d.rmsMm) << " mm]";
  log(s.str());
  std::vector<int> ignored;
  std::vector<Vec3> pts = dwellsForSpheres(dwells, pyr, &ignored);
  for (int k : ignored)
    log("ignored dwell " + std::to_string(k + 1) + " at " + f3(dwells[k].startS) + " s: it is not on a pyramid sphere");
  return pts;
}

void run(const TrackerOptions& o) {
  const FrameDefinition frame =
      readFrame(o.frameFile.empty() ? resourcesDir() + "/Frames/MountingFrame19.frame.json" : o.frameFile);
  const PyramidDefinition pyramid =
      readPyramid(o.pyramidFile.empty() ? resourcesDir() + "/Phantoms/Pyramid13.pyramid.json" : o.pyramidFile);
  VolumeF ct;
  {
    ScopedTimer t("read CT " + o.ct);
    ct = readVolume(o.ct);
  }
  PyramidLocationOptions lo;
  if (!o.alHU.empty()) lo.fiducialWindowHU = std::make_pair(o.alHU[0], o.alHU[1]);
  if (!o.acetalHU.empty()) lo.sphereWindowHU = std::make_pair(o.acetalHU[0], o.acetalHU[1]);
  PyramidInFG pyr;
  {
    ScopedTimer t("located the frame and the pyramid spheres in the CT");
    pyr = locatePyramidInFG(ct, frame, pyramid, lo);
  }
  log("aluminium fiducials: " + pyr.fiducials.extraction.summary() + "; registered to the frame definition with RMS " +
      f3(pyr.fiducials.rmsMm) + " mm" +
      (pyr.fiducials.missingIds.empty() ? "" : " (" + std::to_string(pyr.fiducials.missingIds.size()) + " missing)"));
  log("acetal spheres: " + pyr.spheres.extraction.summary());
  double placement = 0;
  for (size_t k = 0; k < pyr.ids.size(); ++k)
    if (pyr.found[k])
      for (const auto& s : pyramid.spheres)
        if (s.id == pyr.ids[k]) placement = std::max(placement, (pyr.centersFG[k] - s.center).norm());
  log("pyramid placement: spheres up to " + f3(placement) +
      " mm from their nominal FG positions (the CT positions are used)");

  std::vector<Vec3> stylus;
  if (!o.points.empty()) stylus = readTargets(o.points);
  else stylus = stylusFromSequence(o, pyr);
  std::vector<Vec3> mt, fg;
  std::vector<int> ids, dropped;
  pairWithSpheres(stylus, pyr, mt, fg, ids, &dropped);
  for (int id : dropped) log("sphere " + std::to_string(id) + " left out: not found in the CT or not digitised");

  TrackerCalibrationOptions co;
  co.distanceToleranceMm = o.distanceTolerance;
  co.maxFreMm = o.maxFre;
  const TrackerCalibrationResult r = calibrateTracker(mt, fg, ids, co);

  TrackerCalibrationRecord rec;
  rec.trackerToFG = r.trackerToFG;
  rec.date = utcNowIso8601();
  rec.inputs["ct"] = abs(o.ct);
  rec.inputs["frame"] = abs(o.frameFile.empty() ? resourcesDir() + "/Frames/MountingFrame19.frame.json" : o.frameFile);
  rec.inputs["pyramid"] =
      abs(o.pyramidFile.empty() ? resourcesDir() + "/Phantoms/Pyramid13.pyramid.json" : o.pyramidFile);
  if (!o.points.empty()) rec.inputs["points"] = abs(o.points);
  else {
    rec.inputs["sequence"] = abs(o.sequence);
    rec.inputs["tip"] = abs(o.tip);
  }
  rec.freMm = r.fit.freMm;
  rec.treLooMm = r.fit.treLeaveOneOutRmsMm;
  rec.scale = r.fit.scale;
  rec.flags = r.flags;
  for (size_t k = 0; k < ids.size(); ++k)
    rec.points.push_back({ids[k], mt[k], fg[k], r.fit.residualsMm[k], r.fit.treLeaveOneOutMm[k]});
  writeTrackerCalibration(rec, o.out);
  log("wrote TrackerToFG to " + o.out);

  if (o.json) {
    nlohmann::json pts = nlohmann::json::array();
    for (const auto& p : rec.points)
      pts.push_back({{"id", p.id},
                     {"residual_mm", p.residualMm},
                     {"tre_loo_mm", std::isfinite(p.treLooMm) ? nlohmann::json(p.treLooMm) : nlohmann::json()}});
    nlohmann::json T = nlohmann::json::array();
    for (int i = 0; i < 4; ++i)
      T.push_back({r.trackerToFG(i, 0), r.trackerToFG(i, 1), r.trackerToFG(i, 2), r.trackerToFG(i, 3)});
    nlohmann::json j{{"TrackerToFG", T},
                     {"FRE_mm", r.fit.freMm},
                     {"TRE_LOO_mm", std::isfinite(rec.treLooMm) ? nlohmann::json(rec.treLooMm) : nlohmann::json()},
                     {"n_points", ids.size()},
                     {"scale", r.fit.scale},
                     {"max_distance_disagreement_mm", r.distances.maxDisagreementMm},
                     {"fiducial_rms_mm", pyr.fiducials.rmsMm},
                     {"flags", r.flags},
                     {"points", pts},
                     {"out", o.out}};
    std::cout << j.dump() << std::endl;
  } else {
    std::ostringstream s;
    s << "TrackerToFG (T_MT^FG) from " << ids.size() << " spheres: FRE " << f3(r.fit.freMm) << " mm, leave-one-out TRE "
      << f3(rec.treLooMm) << " mm, scale " << f3(r.fit.scale) << ", distance check max "
      << f3(r.distances.maxDisagreementMm) << " mm\n";
    for (int i = 0; i < 4; ++i)
      s << "  [" << f3(r.trackerToFG(i, 0)) << " " << f3(r.trackerToFG(i, 1)) << " " << f3(r.trackerToFG(i, 2)) << " "
        << f3(r.trackerToFG(i, 3)) << "]\n";
    s << "sphere  residual_mm  tre_loo_mm\n";
    for (const auto& p : rec.points) s << "  " << p.id << "  " << f3(p.residualMm) << "  " << f3(p.treLooMm) << "\n";
    for (const auto& f : r.flags) s << "flagged: " << f << "\n";
    std::cout << s.str();
  }
  if (!r.flags.empty()) setExitCode(Flagged);
}

void addCalibrateTrackerCommand(CLI::App& app) {
  auto o = std::make_shared<TrackerOptions>();
  auto* cmd = app.add_subcommand(
      "calibrate-tracker",
      "Tracker-to-frame calibration TrackerToFG (T_MT^FG) from a CT of the pyramid phantom on the mounting frame and "
      "the stylus tip on each pyramid sphere (ascending id order). Exit 3 when the points do not fit.");
  cmd->add_option("--ct", o->ct, "CT of the pyramid on the frame (HU): .nrrd, .mha, .nii.gz or a DICOM folder")
      ->required();
  cmd->add_option("--frame", o->frameFile, "Frame definition (default Resources/Frames/MountingFrame19)");
  cmd->add_option("--pyramid", o->pyramidFile, "Pyramid definition (default Resources/Phantoms/Pyramid13)");
  auto* pts =
      cmd->add_option("--points", o->points, "Digitised stylus tips in MT, CSV with header x,y,z, one per sphere");
  auto* seq = cmd->add_option("--sequence", o->sequence,
                              "Tracked recording (Plus .igs.mha or timestamped pose CSV) with a dwell on each sphere");
  auto* tip = cmd->add_option("--tip", o->tip, "Tip calibration for --sequence (mtfn calibrate-pivot output)");
  cmd->add_option("--tool", o->tool, "Stylus transform in the recording")->capture_default_str();
  pts->excludes(seq);
  seq->needs(tip);
  cmd->add_option("--out", o->out, "Output JSON (mtfn-calibration/1), e.g. TrackerToFG.json")->required();
  cmd->add_option("--al-hu", o->alHU, "Expected HU window LO HI of the aluminium fiducials (default 0.6-1.6 x nominal)")
      ->expected(2);
  cmd->add_option("--acetal-hu", o->acetalHU,
                  "Expected HU window LO HI of the acetal spheres (default 0.6-1.6 x nominal)")
      ->expected(2);
  cmd->add_option("--distance-tolerance", o->distanceTolerance,
                  "Largest per-sphere median disagreement of inter-sphere distances, MT vs CT (mm)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--max-fre", o->maxFre, "FRE above this is flagged, exit 4 (mm)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--dwell-window", o->dwell.windowS, "Dwell detection: window (s)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--dwell-still-mm", o->dwell.stillRmsMm, "Dwell detection: RMS tip motion counted as still (mm)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--dwell-min", o->dwell.minDurationS, "Dwell detection: shortest dwell (s)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--json", o->json, "Print the result as one JSON line on stdout (logs stay on stderr)");
  cmd->callback([o, pts, seq] {
    if (pts->count() == 0 && seq->count() == 0) throw CLI::RequiredError("--points or --sequence (with --tip)");
    run(*o);
  });
}

const CommandRegistration reg{"calibrate-tracker", &addCalibrateTrackerCommand};
} // namespace
} // namespace mtfn::cli
