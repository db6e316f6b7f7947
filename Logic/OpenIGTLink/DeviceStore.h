#pragma once
// The latest value of every OpenIGTLink device, for a navigation loop that polls it: the
// receiving thread puts, any thread reads a copy (images are shared, never copied). Locks
// are held only to swap a pointer or bump a counter, and sequence()/generation() answer
// "anything new?" without locking at all.
#include "OpenIGTLink/MessageContent.h"
#include "OpenIGTLink/MessageFraming.h"

#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace mtfn::igtlink {

using SteadyClock = std::chrono::steady_clock;

/// One received message, decoded. Exactly one of the value fields is set, by `type`.
struct DeviceSample {
  std::string deviceName, type; ///< "NeedleToTracker", "TRANSFORM"
  uint16_t headerVersion = 1;
  double senderTime = 0;            ///< s, the sender's timestamp (Plus: its UTC clock); 0 = unused
  SteadyClock::time_point received; ///< local monotonic clock, when the message's last byte was read
  SteadyClock::time_point stored;   ///< local monotonic clock, when it entered the store
  uint64_t sequence = 0;            ///< 1 for the device's first message, then +1
  Metadata metadata;                ///< version-2 metadata as sent
  /// TRANSFORM and POSITION: T_Device^Frame of "<Device>To<Frame>", mm.
  std::optional<Mat4> transform;
  /// Plus's tool status: the version-2 metadata "TransformStatus" ("OK", "MISSING", ...),
  /// "" when the sender does not say (version 1: Plus then sends valid transforms only).
  std::string toolStatus;
  std::shared_ptr<const ImageContent> image; ///< IMAGE
  std::vector<TrackingElement> trackingData; ///< TDATA
  std::optional<StatusContent> status;       ///< STATUS
  std::optional<StringContent> text;         ///< STRING
};

/// What arrived for one device (name and type) and what went wrong with it.
struct DeviceCounters {
  uint64_t messages = 0;       ///< decoded and stored
  uint64_t badCrc = 0;         ///< dropped: the body's CRC-64 did not match
  uint64_t malformed = 0;      ///< dropped: CRC fine, content did not decode
  uint64_t skippedUnknown = 0; ///< type not handled (or header version > 2), skipped by body size
  uint64_t bytes = 0;          ///< header + body of the stored messages
  uint16_t lastHeaderVersion = 0;
  std::string lastError;    ///< the latest malformed content's reason
  double ratePerSecond = 0; ///< over the last (up to) 64 stored messages
};

struct DeviceReport {
  std::string deviceName, type;
  DeviceCounters counters;
  std::optional<DeviceSample> latest;
};

class DeviceStore {
public:
  /// Store the newest value of (sample.deviceName, sample.type); fills sequence and stored
  /// and returns the stored value.
  std::shared_ptr<const DeviceSample> put(DeviceSample sample, uint64_t messageBytes);
  void countBadCrc(const std::string& device, const std::string& type, uint16_t version);
  void countMalformed(const std::string& device, const std::string& type, uint16_t version, const std::string& why);
  void countSkipped(const std::string& device, const std::string& type, uint16_t version);

  /// A copy of the latest value of a device; `type` "" matches the device's most recent
  /// message of any type.
  std::optional<DeviceSample> latest(const std::string& device, const std::string& type = "") const;
  /// The latest value only when its sequence is above `seen` (then `seen` is updated):
  /// a navigation loop calls this every cycle and copies nothing when nothing is new.
  std::optional<DeviceSample> latestIfNewer(const std::string& device, const std::string& type, uint64_t& seen) const;
  /// Every device seen, sorted by name and type.
  std::vector<DeviceReport> report() const;
  /// Incremented on every put(); read without locking.
  uint64_t generation() const { return generation_.load(std::memory_order_acquire); }
  void clear();

private:
  struct Entry {
    DeviceCounters counters;
    std::shared_ptr<const DeviceSample> latest;
    std::deque<SteadyClock::time_point> recent;
  };
  Entry& entry(const std::string& device, const std::string& type);
  mutable std::mutex mutex_;
  std::map<std::pair<std::string, std::string>, Entry> entries_;
  std::atomic<uint64_t> generation_{0};
};

} // namespace mtfn::igtlink
