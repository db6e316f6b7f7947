#pragma once
// Progress reports of the engine's long calls (registration, C-arm pose, experiments), for a
// log line, a progress bar or a network status message. The engine calls the callback on the
// thread that made the call, between units of work (a CMA-ES generation, a BOBYQA evaluation,
// a batch of grid points), never from its worker threads.
#include <functional>
#include <limits>
#include <string_view>

namespace mtfn {

struct ProgressUpdate {
  /// The stage, a name with static storage: "pose", "translation search", "coarse", "fine".
  std::string_view stage;
  long evaluations = 0; ///< cost evaluations of this stage so far (0 where the stage has none)
  /// The lowest cost this stage has seen so far; NaN while it has none (or has no cost).
  double bestCost = std::numeric_limits<double>::quiet_NaN();
  /// Of the whole call, in [0, 1] and never decreasing between calls: an estimate for a
  /// progress bar (stages weighted by their measured share of the time), not a promise.
  double fraction = 0;
};

/// May be empty: no reports. Must not throw.
using ProgressCallback = std::function<void(const ProgressUpdate&)>;

/// `callback` with the fraction mapped from [0, 1] onto [from, to] (a part of a larger call);
/// empty when `callback` is.
inline ProgressCallback progressPart(const ProgressCallback& callback, double from, double to) {
  if (!callback) return {};
  return [callback, from, to](const ProgressUpdate& u) {
    ProgressUpdate v = u;
    // The ends exactly, so the next part's first report is not below this one's last.
    v.fraction = u.fraction >= 1 ? to : u.fraction <= 0 ? from : from + (to - from) * u.fraction;
    callback(v);
  };
}

} // namespace mtfn
