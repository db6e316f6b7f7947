#pragma once
// Two tasks at once on a persistent helper thread: what the warm re-registration splits each
// DRR with (Docs/Navigation.md "Warm re-registration"). parallelFor starts its threads per
// call, and a new thread on a loaded machine queues behind everything runnable: per DRR that
// wait exceeded the DRR itself. Here the helper sleeps between calls (a waking thread is
// scheduled promptly), and the caller takes the second task over when the helper has not
// started it by the time the first is done, so a helper without a core never stalls it.
#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>

namespace mtfn {

class TaskPairRunner {
public:
  TaskPairRunner();
  ~TaskPairRunner();
  TaskPairRunner(const TaskPairRunner&) = delete;
  TaskPairRunner& operator=(const TaskPairRunner&) = delete;

  /// Runs `first` on the calling thread and `second` on the helper (or on the calling thread
  /// after `first`, when the helper has not taken it by then); returns when both are done and
  /// rethrows the first exception either threw. Not reentrant: one caller at a time.
  void run(const std::function<void()>& first, const std::function<void()>& second);

private:
  enum class State { Idle, Posted, Taken, Done };
  void loop();
  std::mutex mutex_;
  std::condition_variable posted_, done_;
  State state_ = State::Idle;
  const std::function<void()>* task_ = nullptr;
  std::exception_ptr error_;
  bool stop_ = false;
  std::thread thread_;
};

} // namespace mtfn
