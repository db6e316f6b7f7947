#pragma once
// A session replay server on a thread of this process (what `mtfn serve` runs in the
// foreground): for the demo and the navigation benchmark, which play a simulated session to
// their own client over loopback TCP.
#include "OpenIGTLink/SequenceReplay.h"

#include <atomic>
#include <memory>
#include <string>
#include <thread>

namespace mtfn::cli {

class BackgroundReplay {
public:
  /// Binds `address`:`port` at once (port 0: any free port) and starts streaming `recording`
  /// (with options.waitForClient, once the first client connects).
  BackgroundReplay(const std::string& recording, igtlink::ReplayOptions options, int port = 0,
                   const std::string& address = "127.0.0.1");
  ~BackgroundReplay(); ///< stops the stream and the server
  BackgroundReplay(const BackgroundReplay&) = delete;
  BackgroundReplay& operator=(const BackgroundReplay&) = delete;

  int port() const;
  /// Waits for the end of the recording (not looping), lets the queues drain, then stops
  /// the server; returns what was sent.
  igtlink::ReplayStats finish();
  /// Stops the stream now (a looping one too) and the server; returns what was sent.
  igtlink::ReplayStats stop();

private:
  igtlink::SequenceReplay replay_;
  std::unique_ptr<igtlink::IgtlServer> server_;
  std::atomic<bool> stop_{false};
  igtlink::ReplayStats stats_;
  std::thread thread_;
};

} // namespace mtfn::cli
