#include "OpenIGTLink/NavigationFeed.h"

#include "Core/Error.h"

#include <opencv2/imgproc.hpp>

namespace mtfn::igtlink {

MonitorFrame monitorFrameOf(const DeviceSample& s) {
  MonitorFrame f;
  f.senderTime = s.senderTime;
  f.received = s.received;
  if (!s.image || s.image->pixels.empty()) return f;
  const cv::Mat& p = s.image->pixels;
  if (p.depth() == CV_8U) {
    f.image = p; // shared, never written
  } else {
    double lo = 0, hi = 0;
    cv::minMaxLoc(p.reshape(1), &lo, &hi);
    p.convertTo(f.image, CV_8U, hi > lo ? 255.0 / (hi - lo) : 1.0, hi > lo ? -255.0 * lo / (hi - lo) : 0.0);
  }
  if (f.image.channels() == 3) cv::cvtColor(f.image, f.image, cv::COLOR_RGB2BGR); // OpenIGTLink sends RGB
  return f;
}

TrackerSample trackerSampleOf(const DeviceSample& s) {
  TrackerSample t;
  if (s.transform) t.toolToTracker = *s.transform;
  t.status = s.toolStatus;
  t.senderTime = s.senderTime;
  t.received = s.received;
  return t;
}

NavigationFeed::NavigationFeed(std::shared_ptr<DeviceStore> store, NavigationSession& session, FeedNames names)
    : store_(std::move(store)), session_(session), names_(std::move(names)) {
  if (!store_) throw InputError("navigation feed: no device store");
}

NavigationFeed::Poll NavigationFeed::poll() {
  Poll r;
  if (auto ref = store_->latestIfNewer(names_.reference, "TRANSFORM", seenReference_); ref && ref->transform) {
    session_.onReferenceSample(trackerSampleOf(*ref));
    r.reference = true;
  }
  if (auto tool = store_->latestIfNewer(names_.tool, "TRANSFORM", seenTool_); tool && tool->transform) {
    r.toolSample = trackerSampleOf(*tool);
    r.tool = session_.onToolSample(*r.toolSample);
  }
  if (auto img = store_->latestIfNewer(names_.image, "IMAGE", seenImage_); img && img->image) {
    r.frame = true;
    r.newShot = session_.onFrame(monitorFrameOf(*img));
  }
  return r;
}

} // namespace mtfn::igtlink
