#pragma once
// Plays a Plus sequence file (.igs.mha) through an IgtlServer the way PlusServer streams
// live data: at the recorded rate, the frame's image as IMAGE "Image_Reference", each
// "<X>To<Y>Transform" field as TRANSFORM "<X>To<Y>" with Plus's TransformStatus as version-2
// metadata, and a TDATA of the valid tools to clients that asked for it (STT_TDATA). As
// PlusServer with SendValidTransformsOnly, a transform whose status is not OK goes only to
// version-2 clients, which can read its status; version-1 clients see the tool go stale.
#include "IO/PlusSequence.h"
#include "IO/PlusSequenceImages.h"
#include "OpenIGTLink/IgtlServer.h"

#include <atomic>
#include <functional>
#include <memory>
#include <string>

namespace mtfn::igtlink {

struct ReplayOptions {
  bool loop = false;
  double speed = 1.0; ///< 2 = twice the recorded rate
  std::string imageDevice = "Image_Reference";
  /// true: send the file's timestamps (shifted by whole recording lengths when looping), so
  /// a receiver can match them with a truth file; false: the local UTC clock at sending.
  bool recordedTimestamps = true;
  bool waitForClient = false; ///< start the clock when the first client connects
};

struct ReplayStats {
  uint64_t frames = 0, images = 0, transforms = 0, invalidTransforms = 0, loops = 0;
  double seconds = 0;
};

class SequenceReplay {
public:
  /// Reads the header (and checks the image data's layout). InputError naming the file.
  SequenceReplay(const std::string& path, ReplayOptions options);
  const PlusSequence& sequence() const { return sequence_; }
  const PlusImageLayout& images() const { return reader_->layout(); }
  /// Seconds from the first to the last frame.
  double duration() const;

  /// Stream into `server` until the end (or, looping, until `stop`); `onFrame(index)` after
  /// each frame. Returns what was sent.
  ReplayStats run(IgtlServer& server, const std::atomic<bool>& stop, const std::function<void(int)>& onFrame = {});

private:
  ReplayOptions options_;
  PlusSequence sequence_;
  std::unique_ptr<PlusImageReader> reader_;
};

} // namespace mtfn::igtlink
