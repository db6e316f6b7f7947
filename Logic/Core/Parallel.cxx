#include "Core/Parallel.h"

#include <atomic>
#include <exception>
#include <mutex>

namespace mtfn {

void parallelFor(long n, int threads, const std::function<void(long, long)>& body, long grain) {
  if (n <= 0) return;
  if (threads <= 0) threads = defaultThreadCount();
  threads = static_cast<int>(std::min<long>(threads, n));
  if (grain <= 0) grain = std::max(1L, n / (threads * 8L));
  if (threads == 1) {
    body(0, n);
    return;
  }
  std::atomic<long> next{0};
  std::exception_ptr error;
  std::mutex errorMutex;
  auto worker = [&] {
    try {
      for (;;) {
        const long b = next.fetch_add(grain);
        if (b >= n) break;
        body(b, std::min(n, b + grain));
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(errorMutex);
      if (!error) error = std::current_exception();
      next = n;
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(threads - 1);
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

} // namespace mtfn
