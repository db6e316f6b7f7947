#pragma once
// Ctrl-C as a cancellation request: while an object of this class lives, SIGINT (or the
// signal given) cancels the token instead of killing the process, so a command can stop its
// work, say so and exit without leaving half-written output. A second signal while the first
// is being handled gets the default action (the process ends at once), so a stuck run can
// still be killed. One at a time per signal; the handler in place before is restored at the
// end of the scope.
#include "Core/Cancellation.h"

#include <csignal>

namespace mtfn {

class ScopedSignalCancellation {
public:
  explicit ScopedSignalCancellation(CancellationToken token, int signal = SIGINT);
  ~ScopedSignalCancellation();
  ScopedSignalCancellation(const ScopedSignalCancellation&) = delete;
  ScopedSignalCancellation& operator=(const ScopedSignalCancellation&) = delete;

private:
  CancellationToken token_; ///< keeps the state the handler writes alive
  int signal_;
  void (*previous_)(int) = nullptr;
};

} // namespace mtfn
