#pragma once
// The status of a registration result (result.json's "status", RegistrationResult::status)
// as an enum, with its one mapping to and from the file's names.
//   ok             the result is usable and nothing was flagged
//   flagged        usable, with flags (the PnP pose or the registration is suspect)
//   fallback_naive the C-arm pose failed; the intensity registration started from the naive pose
//   failed         no result (a pose-only registration whose pose failed)
//   cancelled      the call was cancelled before it finished: no result (never written to a file)
#include "Core/Error.h"

#include <string>

namespace mtfn {

enum class RegistrationStatus { Ok, Flagged, FallbackNaive, Failed, Cancelled };

inline std::string statusName(RegistrationStatus s) {
  switch (s) {
    case RegistrationStatus::Ok: return "ok";
    case RegistrationStatus::Flagged: return "flagged";
    case RegistrationStatus::FallbackNaive: return "fallback_naive";
    case RegistrationStatus::Failed: return "failed";
    case RegistrationStatus::Cancelled: return "cancelled";
  }
  return "?";
}

/// InputError for a name that is not a status.
inline RegistrationStatus parseStatus(const std::string& name) {
  for (RegistrationStatus s : {RegistrationStatus::Ok, RegistrationStatus::Flagged, RegistrationStatus::FallbackNaive,
                               RegistrationStatus::Failed, RegistrationStatus::Cancelled})
    if (statusName(s) == name) return s;
  throw InputError("registration status '" + name + "': must be ok, flagged, fallback_naive, failed or cancelled");
}

} // namespace mtfn
