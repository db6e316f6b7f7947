#include "OpenIGTLink/SequenceReplay.h"

#include "Core/Error.h"
#include "OpenIGTLink/MessageContent.h"

#include <algorithm>
#include <chrono>
#include <thread>

namespace mtfn::igtlink {

SequenceReplay::SequenceReplay(const std::string& path, ReplayOptions options)
    : options_(std::move(options)),
      sequence_(readPlusSequence(path)),
      reader_(std::make_unique<PlusImageReader>(path)) {
  if (!(options_.speed > 0)) throw InputError("replay speed must be positive");
  if (sequence_.frameCount == 0) throw InputError(path + ": the sequence has no frames");
  if (reader_->layout().hasImages() && reader_->layout().frames != sequence_.frameCount)
    throw InputError(path + ": " + std::to_string(reader_->layout().frames) + " image frames for " +
                     std::to_string(sequence_.frameCount) + " tracked frames");
  for (const auto& [name, track] : sequence_.transforms)
    if (name.size() > kDeviceNameSize)
      throw InputError(path + ": transform '" + name + "' is longer than OpenIGTLink's 20-character device name");
  for (size_t f = 1; f < sequence_.timestamps.size(); ++f)
    if (sequence_.timestamps[f] < sequence_.timestamps[f - 1])
      throw InputError(path + ": frame " + std::to_string(f) + " has a timestamp before the previous frame's");
}

double SequenceReplay::duration() const { return sequence_.timestamps.back() - sequence_.timestamps.front(); }

ReplayStats SequenceReplay::run(IgtlServer& server, const std::atomic<bool>& stop,
                                const std::function<void(int)>& onFrame) {
  using Clock = std::chrono::steady_clock;
  ReplayStats st;
  const auto& ts = sequence_.timestamps;
  const int n = sequence_.frameCount;
  // One recording length plus one typical frame interval between loops.
  std::vector<double> gaps;
  for (int f = 1; f < n; ++f) gaps.push_back(ts[f] - ts[f - 1]);
  std::nth_element(gaps.begin(), gaps.begin() + gaps.size() / 2, gaps.end());
  const double period = duration() + (gaps.empty() ? 1.0 : gaps[gaps.size() / 2]);
  while (options_.waitForClient && !stop && server.clientCount() == 0)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  const Clock::time_point start = Clock::now();
  cv::Mat frame;
  for (uint64_t loop = 0; !stop; ++loop) {
    if (loop > 0) reader_->rewind();
    for (int f = 0; f < n && !stop; ++f) {
      const double t = double(loop) * period + (ts[f] - ts[0]);
      std::this_thread::sleep_until(
          start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(t / options_.speed)));
      const double sendTime =
          options_.recordedTimestamps
              ? ts[f] + double(loop) * period
              : std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
      const uint64_t stamp = timestampFromSeconds(sendTime);
      if (reader_->layout().hasImages() && reader_->next(frame) && reader_->layout().frameValid[size_t(f)]) {
        ImageContent im;
        im.pixels = frame;
        im.spacing = reader_->layout().spacing;
        server.broadcast({"IMAGE", options_.imageDevice, stamp, encodeImage(im), {}, 0});
        st.images += 1;
      }
      std::vector<TrackingElement> valid;
      for (const auto& [name, track] : sequence_.transforms) {
        const std::string& status = track.status[size_t(f)];
        if (status == "ABSENT") continue;
        const bool ok = status == "OK";
        server.broadcast({"TRANSFORM",
                          name,
                          stamp,
                          encodeTransform(track.matrices[size_t(f)]),
                          {{"TransformStatus", {kEncodingUsAscii, status}}},
                          0},
                         ok ? Audience::All : Audience::Version2Only);
        st.transforms += 1;
        st.invalidTransforms += ok ? 0 : 1;
        if (ok && name.size() <= kDeviceNameSize) valid.push_back({name, 2, track.matrices[size_t(f)]});
      }
      if (!valid.empty())
        server.broadcast({"TDATA", "TrackerData", stamp, encodeTrackingData(valid), {}, 0},
                         Audience::TrackingDataSubscribers);
      st.frames += 1;
      if (onFrame) onFrame(f);
    }
    st.loops = loop + 1;
    if (!options_.loop) break;
  }
  st.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return st;
}

} // namespace mtfn::igtlink
