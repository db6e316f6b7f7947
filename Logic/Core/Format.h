#pragma once
// Numbers in messages: fixed-point with a chosen number of decimals ("1.25 mm").
#include <sstream>
#include <string>

namespace mtfn {

inline std::string formatFixed(double x, int decimals = 2) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(decimals);
  s << x;
  return s.str();
}

} // namespace mtfn
