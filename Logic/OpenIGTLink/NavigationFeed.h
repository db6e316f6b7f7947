#pragma once
// The adapter between the receiver and the navigation session: it polls the DeviceStore for
// the monitor image and the tool and reference transforms and hands them to the session as
// plain values (the session itself knows nothing of OpenIGTLink).
#include "Navigation/NavigationSession.h"
#include "OpenIGTLink/DeviceStore.h"

#include <memory>
#include <optional>
#include <string>

namespace mtfn::igtlink {

struct FeedNames {
  std::string image = "Image_Reference";
  std::string tool = "NeedleToTracker";
  std::string reference = "ReferenceToTracker";
};

/// A received IMAGE as a monitor frame (8-bit grey or BGR; 16-bit scaled to 8 bits).
MonitorFrame monitorFrameOf(const DeviceSample& image);
/// A received TRANSFORM as a tracker sample (its status, sender and receive times).
TrackerSample trackerSampleOf(const DeviceSample& transform);

class NavigationFeed {
public:
  NavigationFeed(std::shared_ptr<DeviceStore> store, NavigationSession& session, FeedNames names = {});

  struct Poll {
    bool frame = false, newShot = false, reference = false;
    std::optional<NavigationState> tool; ///< set when a new tool sample was navigated
    std::optional<TrackerSample> toolSample;
  };
  /// Whatever arrived since the last call, handed over in order: reference, tool, image (the
  /// tool's update never waits for a frame's thumbnail; a new shot is calibrated in the
  /// background anyway, so the order does not change what the tool sample is navigated on).
  Poll poll();

private:
  std::shared_ptr<DeviceStore> store_;
  NavigationSession& session_;
  FeedNames names_;
  uint64_t seenImage_ = 0, seenTool_ = 0, seenReference_ = 0;
};

} // namespace mtfn::igtlink
