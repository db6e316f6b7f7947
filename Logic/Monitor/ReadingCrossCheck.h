#pragma once
// The gantry angles read from the monitor checked against the C-arm pose the fiducials give
// (Docs/Monitor.md "Cross-check with the pose"). OCR can misread a glyph alike in every
// rendering (a 0 read as 6, a dropped decimal point: "17.8" as "178"); the PnP pose
// T_FG^Source, with the field generator in its nominal mounting on the table, implies the
// angles independently of the text. A valid angle further than the tolerance from them is no
// longer valid: flagged `disagrees_with_pose`, its value dropped.
#include "Geometry/RigidTransform.h"
#include "Monitor/OverlayReader.h"

namespace mtfn {

struct ReadingCrossCheckOptions {
  /// T_FG^LPS's rotation of the set-up: the FG frame's axes in the table's LPS (default the
  /// nominal mounting of fgToLPSNominal: +x_FG left, +y_FG head, +z_FG anterior).
  Mat3 fgToTableRotation;
  /// Degrees between a read angle and the pose's before the reading is refused: the FG's
  /// mounting on the table and the gantry's angle display (+-1 deg) both stand in it.
  double toleranceDeg = 4;
  ReadingCrossCheckOptions();
};

struct AngleCrossCheck {
  double poseDeg = 0; ///< the angle T_FG^Source implies (LAO > 0 / CRA > 0)
  std::optional<double> readDeg;
  bool disagrees = false;
};

struct ReadingCrossCheck {
  AngleCrossCheck primary, secondary;
};

/// Checks the valid primary and secondary fields of `reading` against T_FG^Source (mm, the
/// PnP pose of the same frame); a field that disagrees loses its validity and its value
/// (the reading's primaryDeg / secondaryDeg too), flagged "disagrees_with_pose", and the
/// reading's flags gain "<field>:disagrees_with_pose". Held (not valid) values are left as
/// they are. InputError when FGToSource is not rigid.
ReadingCrossCheck crossCheckAngles(MonitorReading& reading, const Mat4& FGToSource,
                                   const ReadingCrossCheckOptions& options = {});

} // namespace mtfn
