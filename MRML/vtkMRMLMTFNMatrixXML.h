#pragma once
// Matrices in a node's XML attributes at full double precision (private to the MRML
// library). Slicer's vtkMRMLWriteXMLMatrix4x4Macro writes with the stream's precision (6
// significant digits by default), which would move a stored calibration by up to ~1e-3 mm
// and break its rigidity at 1e-6: these write 17 digits, so a scene round trip is exact.
#include <vtkMatrix4x4.h>

#include <cstdio>
#include <sstream>
#include <string>

namespace mtfnmrml {

/// The first `rows` rows of m, row-major, separated by spaces.
inline std::string matrixToString(vtkMatrix4x4* m, int rows = 4) {
  std::ostringstream s;
  s.precision(17);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < 4; ++c) s << (r || c ? " " : "") << m->GetElement(r, c);
  return s.str();
}

/// Parse exactly rows x 4 finite numbers into the first `rows` rows of m (other rows untouched).
/// False, m unchanged, when the text does not hold them.
inline bool matrixFromString(const char* text, vtkMatrix4x4* m, int rows = 4) {
  std::istringstream s(text ? text : "");
  double v[16];
  for (int i = 0; i < rows * 4; ++i)
    if (!(s >> v[i]) || !(v[i] - v[i] == 0)) return false;
  std::string rest;
  if (s >> rest) return false;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < 4; ++c) m->SetElement(r, c, v[4 * r + c]);
  return true;
}

} // namespace mtfnmrml
