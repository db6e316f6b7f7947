#include "Core/SignalCancellation.h"

#include <time.h>
#include <stdexcept>
#include <string>

namespace mtfn {
namespace {

// The handler may only touch lock-free atomics (C++17 [support.signal]): the flag to set,
// published through a lock-free atomic pointer. SIGINT and SIGTERM have one slot each.
constexpr int slots = 2;
std::atomic<std::atomic<bool>*> g_flags[slots];
std::atomic<long long> g_signalledNs[slots]; ///< CLOCK_MONOTONIC at the signal, 0: none
static_assert(std::atomic<std::atomic<bool>*>::is_always_lock_free, "the handler must stay lock-free");
static_assert(std::atomic<long long>::is_always_lock_free, "the handler must stay lock-free");

/// clock_gettime is async-signal-safe (POSIX); std::chrono's clocks are not promised to be.
long long monotonicNs() {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (long long)t.tv_sec * 1000000000LL + t.tv_nsec;
}

int slotOf(int signal) {
  if (signal == SIGINT) return 0;
  if (signal == SIGTERM) return 1;
  throw std::invalid_argument("ScopedSignalCancellation: only SIGINT and SIGTERM, not signal " +
                              std::to_string(signal));
}

extern "C" void cancelOnSignal(int signal) {
  const int slot = signal == SIGINT ? 0 : 1;
  g_signalledNs[slot].store(monotonicNs());
  std::atomic<bool>* flag = g_flags[slot].load();
  if (flag) flag->store(true);
  // The next one ends the process (std::signal on the signal being handled is allowed here).
  std::signal(signal, SIG_DFL);
}

} // namespace

ScopedSignalCancellation::ScopedSignalCancellation(CancellationToken token, int signal)
    : token_(std::move(token)), signal_(signal) {
  std::atomic<bool>* expected = nullptr;
  if (!g_flags[slotOf(signal)].compare_exchange_strong(expected, token_.state_.get()))
    throw std::logic_error("ScopedSignalCancellation: the signal is already handled by another one");
  g_signalledNs[slotOf(signal)].store(0);
  previous_ = std::signal(signal, cancelOnSignal);
  if (previous_ == SIG_ERR) {
    g_flags[slotOf(signal)].store(nullptr);
    throw std::runtime_error("ScopedSignalCancellation: cannot install the signal handler");
  }
}

double ScopedSignalCancellation::secondsSinceSignal() const {
  const long long at = g_signalledNs[slotOf(signal_)].load();
  return at == 0 ? -1 : double(monotonicNs() - at) * 1e-9;
}

ScopedSignalCancellation::~ScopedSignalCancellation() {
  std::signal(signal_, previous_);
  g_flags[slotOf(signal_)].store(nullptr);
}

} // namespace mtfn
