#pragma once
// What a caller hands a long engine call besides its inputs: where progress goes and how
// to stop it. Both optional: a default RunControl reports nothing and is never cancelled.
#include "Core/Cancellation.h"
#include "Core/Progress.h"

namespace mtfn {

struct RunControl {
  ProgressCallback progress;
  CancellationToken cancel;

  bool cancelled() const noexcept { return cancel.cancelled(); }
  void report(const ProgressUpdate& u) const {
    if (progress) progress(u);
  }
  /// The same token, with the progress fraction mapped onto [from, to] (progressPart).
  RunControl part(double from, double to) const { return {progressPart(progress, from, to), cancel}; }
};

} // namespace mtfn
