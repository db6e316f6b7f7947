#pragma once
// Cooperative cancellation of the engine's long calls. The caller keeps a copy of the token
// and calls cancel() from any thread (or a signal handler); the engine polls cancelled() at
// least once per unit of work (a CMA-ES generation, a BOBYQA evaluation, a batch of grid
// points) and returns with a "cancelled" status instead of a result.
#include <atomic>
#include <memory>

namespace mtfn {

class CancellationToken {
public:
  /// A fresh token, not cancelled. Copies share its state: cancelling one cancels all.
  CancellationToken() : state_(std::make_shared<std::atomic<bool>>(false)) {}

  /// Request cancellation; it cannot be undone. One lock-free atomic store, so safe from
  /// any thread and from a signal handler (ScopedSignalCancellation).
  void cancel() const noexcept { state_->store(true, std::memory_order_release); }
  /// One atomic load: cheap enough to poll in a loop.
  bool cancelled() const noexcept { return state_->load(std::memory_order_acquire); }

private:
  friend class ScopedSignalCancellation;
  static_assert(std::atomic<bool>::is_always_lock_free, "cancel() must be safe in a signal handler");
  std::shared_ptr<std::atomic<bool>> state_;
};

} // namespace mtfn
