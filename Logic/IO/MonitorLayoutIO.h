#pragma once
// The monitor layout file (JSON, "mtfn-monitor-layout/1"; format in Docs/Monitor.md) and
// grabbed monitor frames (PNG, JPEG, TIFF, BMP; colour kept) from and to files.
#include "Monitor/MonitorLayout.h"

#include <opencv2/core.hpp>

#include <istream>
#include <string>

namespace mtfn {

/// Read and validate a layout; any problem is an InputError naming the file and the field.
MonitorLayout readMonitorLayout(const std::string& path);
/// The same from the file's content (`name` stands for the file in messages).
MonitorLayout readMonitorLayout(std::istream& in, const std::string& name);
/// Write a layout (validated first), atomically.
void writeMonitorLayout(const MonitorLayout& layout, const std::string& path);

/// A grabbed frame as stored: CV_8U or CV_16U, 1 (grey) or 3 (BGR) channels; alpha dropped.
/// A missing, unreadable or empty file is an InputError naming it.
cv::Mat readMonitorFrame(const std::string& path);

} // namespace mtfn
