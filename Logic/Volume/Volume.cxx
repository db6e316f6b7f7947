#include "Volume/Volume.h"

#include <cmath>
#include <sstream>

namespace mtfn {

template <class T>
std::string volumeProblem(const Volume<T>& v) {
  std::ostringstream s;
  if (v.size[0] <= 0 || v.size[1] <= 0 || v.size[2] <= 0) {
    s << "it has no voxels (size " << v.size[0] << "x" << v.size[1] << "x" << v.size[2] << ")";
  } else if (v.voxels.size() != v.voxelCount()) {
    s << "it holds " << v.voxels.size() << " voxel values for a " << v.size[0] << "x" << v.size[1] << "x" << v.size[2]
      << " grid";
  } else if (!v.spacing.allFinite() || v.spacing.minCoeff() <= 0.0) {
    s << "its spacing (" << v.spacing.transpose() << ") mm is not positive";
  } else if (!v.origin.allFinite()) {
    s << "its origin is not finite";
  } else if (!v.direction.allFinite() ||
             (v.direction.transpose() * v.direction - Mat3::Identity()).cwiseAbs().maxCoeff() > 1e-4) {
    s << "its direction matrix is not orthonormal";
  }
  return s.str();
}

template std::string volumeProblem(const Volume<float>&);
template std::string volumeProblem(const Volume<std::int16_t>&);
template std::string volumeProblem(const Volume<std::uint8_t>&);

} // namespace mtfn
