#pragma once
// Wall and CPU time of a pipeline's steps, for the figures a caller reports (the
// conditioning's and the decomposition's per-step milliseconds). CPU is the whole
// process's (all threads): on a shared machine it moves far less than the wall clock.
#include <chrono>
#include <ctime>
#include <string>
#include <vector>

namespace mtfn {

struct StepTime {
  std::string step;
  double wallMs = 0, cpuMs = 0;
};

class StepTimer {
public:
  StepTimer() { restart(); }
  /// Record the time since the last mark (or construction) as `step` and start the next.
  void mark(std::vector<StepTime>& into, const std::string& step) {
    const auto w = std::chrono::steady_clock::now();
    const double c = processCpuMs();
    into.push_back({step, 1e3 * std::chrono::duration<double>(w - wall_).count(), c - cpu_});
    wall_ = w;
    cpu_ = c;
  }
  void restart() {
    wall_ = std::chrono::steady_clock::now();
    cpu_ = processCpuMs();
  }
  static double processCpuMs() {
    timespec t{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return 1e3 * double(t.tv_sec) + 1e-6 * double(t.tv_nsec);
  }

private:
  std::chrono::steady_clock::time_point wall_;
  double cpu_ = 0;
};

} // namespace mtfn
