#pragma once
// A monitor layout proposed from one frame of a C-arm nobody has configured yet: the area
// outside the fluoroscopic region is searched for text lines, each is read once, and the
// lines that parse as a SID, a primary or a secondary angle or a zoom become the layout's
// fields (their regions widened for longer values). About 0.1-0.3 s (Docs/Monitor.md).
#include "Monitor/MonitorCrop.h"
#include "Monitor/MonitorLayout.h"
#include "Monitor/OverlayReader.h"

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace mtfn {

struct LayoutSearchLine {
  cv::Rect box;     ///< the text line found, px of the frame
  std::string text; ///< what was read
  std::string kind; ///< the field kind it parsed as, "" when none
};

struct LayoutSearchResult {
  MonitorLayout layout;                ///< fields found (possibly none); fluoro_region from the crop
  std::vector<LayoutSearchLine> lines; ///< every text line looked at, for diagnostics
};

/// Search `frame` outside `crop` (the whole frame when crop.found is false) for the known
/// labels. The frame must be 8/16-bit grey or BGR (InputError otherwise).
LayoutSearchResult discoverMonitorLayout(OverlayReader& reader, const cv::Mat& frame, const MonitorCrop& crop);

} // namespace mtfn
