#include "DRR/AttenuationVolume.h"

#include "Core/Error.h"
#include "Core/Parallel.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <sstream>

namespace mtfn {

namespace {

void checkOptions(const AttenuationOptions& o, bool needMuWater) {
  if (needMuWater && (!std::isfinite(o.muWater) || o.muWater <= 0.0)) {
    std::ostringstream s;
    s << "attenuation volume: mu_water " << o.muWater << " /mm is not a positive number";
    throw InputError(s.str());
  }
  for (int a = 0; a < 3; ++a)
    if (o.downsample[a] < 1)
      throw InputError("attenuation volume: down-sampling factor " + std::to_string(o.downsample[a]) + " along axis " +
                       std::to_string(a) + " is not >= 1");
}

struct SliceBox {
  int lo[2] = {std::numeric_limits<int>::max(), std::numeric_limits<int>::max()};
  int hi[2] = {-1, -1};
  bool any = false;
};

} // namespace

template <class Map>
AttenuationVolume AttenuationVolume::build(const VolumeF& in, const AttenuationOptions& options, Map map) {
  const std::string problem = volumeProblem(in);
  if (!problem.empty()) throw InputError("attenuation volume: the input volume is unusable: " + problem);

  AttenuationVolume out;
  const auto& f = options.downsample;
  out.factor_ = f;
  for (int a = 0; a < 3; ++a) {
    out.size_[a] = (in.size[a] + f[a] - 1) / f[a];
    out.psize_[a] = out.size_[a] + 2;
  }
  out.spacing_ = in.spacing.cwiseProduct(Vec3(f[0], f[1], f[2]));
  out.direction_ = in.direction;
  // The coarse voxel's centre is the mean of the centres of the full block it averages.
  out.origin_ = in.physicalPoint(Vec3((f[0] - 1) / 2.0, (f[1] - 1) / 2.0, (f[2] - 1) / 2.0));
  out.data_.assign(static_cast<std::size_t>(out.psize_[0]) * out.psize_[1] * out.psize_[2], 0.0f);

  const int nI = out.size_[0], nJ = out.size_[1], nK = out.size_[2];
  const double norm = 1.0 / (static_cast<double>(f[0]) * f[1] * f[2]);
  std::vector<SliceBox> boxes(nK);
  std::atomic<long> badVoxel{-1};

  parallelFor(nK, options.threads, [&](long kb, long ke) {
    std::vector<double> acc(static_cast<std::size_t>(nI) * nJ);
    for (long K = kb; K < ke; ++K) {
      std::fill(acc.begin(), acc.end(), 0.0);
      const int k0 = static_cast<int>(K) * f[2], k1 = std::min(in.size[2], k0 + f[2]);
      for (int k = k0; k < k1; ++k) {
        for (int j = 0; j < in.size[1]; ++j) {
          const float* src = &in.voxels[in.offset(0, j, k)];
          double* row = &acc[static_cast<std::size_t>(j / f[1]) * nI];
          for (int I = 0, i = 0; I < nI; ++I) {
            double sum = 0.0;
            for (const int iEnd = std::min(in.size[0], i + f[0]); i < iEnd; ++i) {
              const float m = map(src[i]);
              if (!(m >= 0.0f && m <= std::numeric_limits<float>::max()))
                badVoxel = static_cast<long>(in.offset(i, j, k));
              sum += m;
            }
            row[I] += sum;
          }
        }
      }
      SliceBox& box = boxes[K];
      for (int J = 0; J < nJ; ++J) {
        float* dst = &out.data_[out.paddedOffset(0, J, static_cast<int>(K))];
        const double* row = &acc[static_cast<std::size_t>(J) * nI];
        for (int I = 0; I < nI; ++I) {
          const float v = static_cast<float>(row[I] * norm);
          dst[I] = v;
          if (v > 0.0f) {
            box.any = true;
            box.lo[0] = std::min(box.lo[0], I);
            box.hi[0] = std::max(box.hi[0], I);
            box.lo[1] = std::min(box.lo[1], J);
            box.hi[1] = std::max(box.hi[1], J);
          }
        }
      }
    }
  });

  if (badVoxel >= 0) {
    const long o = badVoxel, i = o % in.size[0], j = (o / in.size[0]) % in.size[1],
               k = o / (static_cast<long>(in.size[0]) * in.size[1]);
    std::ostringstream s;
    s << "attenuation volume: voxel (" << i << ", " << j << ", " << k << ") holds " << in.voxels[o]
      << ", which maps to a negative or non-finite attenuation";
    throw InputError(s.str());
  }

  IndexBox& nz = out.nonZero_;
  nz.lo = {nI, nJ, nK};
  nz.hi = {-1, -1, -1};
  for (int K = 0; K < nK; ++K) {
    const SliceBox& b = boxes[K];
    if (!b.any) continue;
    for (int a = 0; a < 2; ++a) {
      nz.lo[a] = std::min(nz.lo[a], b.lo[a]);
      nz.hi[a] = std::max(nz.hi[a], b.hi[a]);
    }
    nz.lo[2] = std::min(nz.lo[2], K);
    nz.hi[2] = std::max(nz.hi[2], K);
  }
  return out;
}

AttenuationVolume AttenuationVolume::fromCT(const VolumeF& ctHU, const AttenuationOptions& options) {
  checkOptions(options, true);
  const double muWater = options.muWater;
  // NaN HU would be clamped to 0 by huToMu; let it through as NaN so it is reported.
  return build(ctHU, options, [muWater](float hu) {
    return std::isfinite(hu) ? huToMu(hu, muWater) : std::numeric_limits<float>::quiet_NaN();
  });
}

AttenuationVolume AttenuationVolume::fromMu(const VolumeF& mu, const AttenuationOptions& options) {
  checkOptions(options, false);
  return build(mu, options, [](float m) { return m; });
}

VolumeF AttenuationVolume::toVolume() const {
  VolumeF v(size_, spacing_, origin_, direction_);
  for (int k = 0; k < size_[2]; ++k)
    for (int j = 0; j < size_[1]; ++j)
      std::copy_n(&data_[paddedOffset(0, j, k)], size_[0], &v.voxels[v.offset(0, j, k)]);
  return v;
}

} // namespace mtfn
