#include "OpenIGTLink/DeviceStore.h"

namespace mtfn::igtlink {

DeviceStore::Entry& DeviceStore::entry(const std::string& device, const std::string& type) {
  return entries_[{device, type}];
}

std::shared_ptr<const DeviceSample> DeviceStore::put(DeviceSample s, uint64_t messageBytes) {
  auto stored = std::make_shared<DeviceSample>(std::move(s));
  std::lock_guard<std::mutex> lock(mutex_);
  Entry& e = entry(stored->deviceName, stored->type);
  e.counters.messages += 1;
  e.counters.bytes += messageBytes;
  e.counters.lastHeaderVersion = stored->headerVersion;
  stored->sequence = e.counters.messages;
  e.recent.push_back(stored->received);
  if (e.recent.size() > 64) e.recent.pop_front();
  if (e.recent.size() >= 2) {
    const double span = std::chrono::duration<double>(e.recent.back() - e.recent.front()).count();
    e.counters.ratePerSecond = span > 0 ? double(e.recent.size() - 1) / span : 0;
  }
  stored->stored = SteadyClock::now();
  e.latest = stored;
  generation_.fetch_add(1, std::memory_order_release);
  return stored;
}

void DeviceStore::countBadCrc(const std::string& device, const std::string& type, uint16_t version) {
  std::lock_guard<std::mutex> lock(mutex_);
  Entry& e = entry(device, type);
  e.counters.badCrc += 1;
  e.counters.lastHeaderVersion = version;
}

void DeviceStore::countMalformed(const std::string& device, const std::string& type, uint16_t version,
                                 const std::string& why) {
  std::lock_guard<std::mutex> lock(mutex_);
  Entry& e = entry(device, type);
  e.counters.malformed += 1;
  e.counters.lastHeaderVersion = version;
  e.counters.lastError = why;
}

void DeviceStore::countSkipped(const std::string& device, const std::string& type, uint16_t version) {
  std::lock_guard<std::mutex> lock(mutex_);
  Entry& e = entry(device, type);
  e.counters.skippedUnknown += 1;
  e.counters.lastHeaderVersion = version;
}

std::optional<DeviceSample> DeviceStore::latest(const std::string& device, const std::string& type) const {
  std::shared_ptr<const DeviceSample> best;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto it = entries_.lower_bound({device, ""}); it != entries_.end() && it->first.first == device; ++it) {
      if (!it->second.latest || (!type.empty() && it->first.second != type)) continue;
      if (!best || it->second.latest->stored > best->stored) best = it->second.latest;
    }
  }
  if (!best) return std::nullopt;
  return *best;
}

std::optional<DeviceSample> DeviceStore::latestIfNewer(const std::string& device, const std::string& type,
                                                       uint64_t& seen) const {
  std::shared_ptr<const DeviceSample> s;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = entries_.find({device, type});
    if (it == entries_.end() || !it->second.latest || it->second.latest->sequence <= seen) return std::nullopt;
    s = it->second.latest;
  }
  seen = s->sequence;
  return *s;
}

std::vector<DeviceReport> DeviceStore::report() const {
  std::vector<DeviceReport> out;
  std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& [key, e] : entries_) {
    DeviceReport r{key.first, key.second, e.counters, std::nullopt};
    if (e.latest) r.latest = *e.latest;
    out.push_back(std::move(r));
  }
  return out;
}

void DeviceStore::clear() {
  std::lock_guard<std::mutex> lock(mutex_);
  entries_.clear();
}

} // namespace mtfn::igtlink
