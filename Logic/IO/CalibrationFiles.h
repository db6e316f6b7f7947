#pragma once
// The calibration files (Docs/Formats.md conventions: "format", 4x4 nested arrays, atomic
// writes, readers naming the file and the field). Documented in Docs/Calibration.md.
//   mtfn-calibration/1       TrackerToFG (T_MT^FG) with its fit statistics
//   mtfn-tool-calibration/1  <Tool>TipTo<Tool> (for example StylusTipToStylus) from pivoting
#include "Geometry/RigidTransform.h"

#include <istream>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace mtfn {

/// Current time as ISO 8601 UTC, "2024-05-17T09:41:07Z".
std::string utcNowIso8601();

struct TrackerCalibrationRecord {
  Mat4 trackerToFG = Mat4::Identity();       ///< T_MT^FG, mm
  std::string date;                          ///< ISO 8601 UTC
  std::map<std::string, std::string> inputs; ///< role ("ct", "frame", "pyramid", "points", ...) -> path
  double freMm = 0;
  double treLooMm = 0; ///< RMS leave-one-out TRE (NaN written as null)
  double scale = 1;    ///< Umeyama scale (units check)
  std::vector<std::string> flags;
  struct Point {
    int id = 0;
    Vec3 trackerMm{0, 0, 0}, fgMm{0, 0, 0};
    double residualMm = 0, treLooMm = 0;
  };
  std::vector<Point> points;
};

void writeTrackerCalibration(const TrackerCalibrationRecord& record, const std::string& path);
/// Validates format, a rigid TrackerToFG and the statistics; InputError naming file and field.
TrackerCalibrationRecord readTrackerCalibration(const std::string& path);
/// The same from the file's content (`name` stands for the file in messages).
TrackerCalibrationRecord readTrackerCalibration(std::istream& in, const std::string& name);

struct ToolCalibrationRecord {
  std::string name = "StylusTipToStylus"; ///< the transform's name, also its JSON key
  std::string tool = "StylusToTracker";   ///< the tracked transform that was pivoted
  Mat4 tipToTool = Mat4::Identity();      ///< T_ToolTip^Tool, mm
  Vec3 pivotInTrackerMm{0, 0, 0};
  double rmsErrorMm = 0, meanErrorMm = 0, maxErrorMm = 0;
  int posesUsed = 0, outliers = 0, skippedInvalid = 0;
  double rotationSpreadDeg = 0, weakestAxisSpreadDeg = 0;
  std::vector<std::string> flags; ///< "many_outliers"
  std::string date;
  std::map<std::string, std::string> inputs;
};

/// "<X>TipTo<X>" for a tool transform "<X>To<Frame>" ("StylusToTracker" -> "StylusTipToStylus").
std::string tipTransformName(const std::string& toolTransform);

void writeToolCalibration(const ToolCalibrationRecord& record, const std::string& path);
/// Reads an mtfn-tool-calibration/1 file; the tip transform is the field named by
/// "name". InputError naming the file and the field.
ToolCalibrationRecord readToolCalibration(const std::string& path);
/// The same from the file's content (`name` stands for the file in messages).
ToolCalibrationRecord readToolCalibration(std::istream& in, const std::string& name);

} // namespace mtfn
