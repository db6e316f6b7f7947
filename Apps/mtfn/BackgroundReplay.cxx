#include "BackgroundReplay.h"

#include <chrono>

namespace mtfn::cli {

using namespace mtfn::igtlink;

BackgroundReplay::BackgroundReplay(const std::string& recording, ReplayOptions options, int port,
                                   const std::string& address)
    : replay_(recording, options) {
  ServerOptions so;
  so.address = address;
  so.port = port;
  server_ = std::make_unique<IgtlServer>(so);
  server_->start();
  thread_ = std::thread([this] { stats_ = replay_.run(*server_, stop_); });
}

BackgroundReplay::~BackgroundReplay() { stop(); }

int BackgroundReplay::port() const { return server_->port(); }

ReplayStats BackgroundReplay::finish() {
  if (thread_.joinable()) thread_.join();
  // Let queued messages leave before closing the connections (as mtfn serve does).
  for (int i = 0; i < 100 && server_; ++i) {
    bool empty = true;
    for (const auto& c : server_->stats().clients) empty = empty && c.queuedBytes == 0;
    if (empty) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return stop();
}

ReplayStats BackgroundReplay::stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
  if (server_) server_->stop();
  return stats_;
}

} // namespace mtfn::cli
