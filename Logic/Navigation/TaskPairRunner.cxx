#include "Navigation/TaskPairRunner.h"

namespace mtfn {

TaskPairRunner::TaskPairRunner() : thread_([this] { loop(); }) {}

TaskPairRunner::~TaskPairRunner() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  posted_.notify_all();
  thread_.join();
}

void TaskPairRunner::loop() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    posted_.wait(lock, [this] { return stop_ || state_ == State::Posted; });
    if (stop_) return;
    state_ = State::Taken;
    const std::function<void()>* task = task_;
    lock.unlock();
    std::exception_ptr error;
    try {
      (*task)();
    } catch (...) { error = std::current_exception(); }
    lock.lock();
    error_ = error;
    state_ = State::Done;
    done_.notify_all();
  }
}

void TaskPairRunner::run(const std::function<void()>& first, const std::function<void()>& second) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    task_ = &second;
    error_ = nullptr;
    state_ = State::Posted;
  }
  posted_.notify_one();
  std::exception_ptr error;
  try {
    first();
  } catch (...) { error = std::current_exception(); }
  std::unique_lock<std::mutex> lock(mutex_);
  if (state_ == State::Posted) { // the helper has not started: take it back
    state_ = State::Idle;
    task_ = nullptr;
    lock.unlock();
    if (!error) second();
  } else {
    done_.wait(lock, [this] { return state_ == State::Done; });
    state_ = State::Idle;
    task_ = nullptr;
    if (!error) error = error_;
  }
  if (error) std::rethrow_exception(error);
}

} // namespace mtfn
