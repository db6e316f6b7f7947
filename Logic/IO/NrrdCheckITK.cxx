// A NRRD header's space directions, checked before ITK reads the file (ITKSupport.h,
// nrrdProblem): ITK reads an axis whose direction is "none" as a spatial axis of 1 mm, so a
// header that leaves an axis of a CT without a direction would give an invented geometry.
#include "IO/ITKSupport.h"

#include <fstream>

namespace mtfn::itkbridge {

std::string nrrdProblem(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  if (!std::getline(in, line) || line.rfind("NRRD", 0) != 0) return "";
  // The header ends at the first empty line; it is a few hundred bytes.
  for (int n = 0; n < 256 && std::getline(in, line) && !line.empty() && line != "\r"; ++n) {
    if (line.rfind("space directions:", 0) == 0 && line.find("none") != std::string::npos)
      return "its header's space directions name an axis \"none\" (" + line.substr(17) +
             "): every axis of a volume needs a direction and a spacing";
  }
  return "";
}

} // namespace mtfn::itkbridge
