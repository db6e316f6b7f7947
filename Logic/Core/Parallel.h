#pragma once
// A minimal parallel loop on std::thread. The engine's hot loops (DRR rays, phantom
// slices, similarity rows) split an index range into contiguous chunks; no task queue
// is needed for that, and keeping it here avoids an OpenMP/TBB dependency.
#include <algorithm>
#include <functional>
#include <thread>
#include <vector>

namespace mtfn {

/// Threads used when a caller passes 0: all hardware threads.
inline int defaultThreadCount() { return std::max(1u, std::thread::hardware_concurrency()); }

/// Call body(begin, end) on `threads` contiguous sub-ranges of [0, n) (interleaved in
/// `grain`-sized blocks so uneven work still balances). threads <= 0 means all cores.
/// body must be safe to run concurrently on disjoint ranges. Exceptions are rethrown.
void parallelFor(long n, int threads, const std::function<void(long begin, long end)>& body, long grain = 0);

} // namespace mtfn
