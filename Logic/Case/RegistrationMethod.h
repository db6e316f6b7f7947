#pragma once
// The method of a registration result (result.json's "method", RegistrationResult::method,
// a study row's "method") as an enum, with its one mapping to and from the file's names.
//   Pose      the C-arm pose alone (`mtfn pose`): T_FG^Source and P, no patient registration
//   Ours      PnP pose, then the two-level intensity registration (Docs/Algorithms.md §12)
//   Naive     the nominal pose from the C-arm angles, then a wider intensity registration
//   PoseOnly  the PnP pose composed with a fixed correction T_Patient^FG, no intensity step
#include "Core/Error.h"

#include <string>

namespace mtfn {

enum class RegistrationMethod { Pose, Ours, Naive, PoseOnly };

inline std::string methodName(RegistrationMethod m) {
  switch (m) {
    case RegistrationMethod::Pose: return "pose";
    case RegistrationMethod::Ours: return "ours";
    case RegistrationMethod::Naive: return "naive";
    case RegistrationMethod::PoseOnly: return "pose-only";
  }
  return "?";
}

/// InputError for a name that is not a method.
inline RegistrationMethod parseMethod(const std::string& name) {
  for (RegistrationMethod m :
       {RegistrationMethod::Pose, RegistrationMethod::Ours, RegistrationMethod::Naive, RegistrationMethod::PoseOnly})
    if (methodName(m) == name) return m;
  throw InputError("registration method '" + name + "': must be pose, ours, naive or pose-only");
}

} // namespace mtfn
