// The DRR ray caster under Google Benchmark: the paper's geometry (1017^2 detector of
// 0.29 mm, SID 1000 mm, source 600 mm from the CT centre, AP) at levels 8, 4, 2, 1, on the
// project's torso phantom on the paper's grid (365 x 280 x 797 voxels, 0.8 x 0.8 x 0.5 mm),
// with the data resident in memory. Configurations per level:
//   PerLevelPlanes  - the level's block-averaged volume, voxel-plane sampling (what the
//                     registration uses: LevelVolumes::castOptions)
//   PerLevelUniform - the same volume, trilinear every max(footprint, voxel) mm
//   FullResDefault  - the full-resolution volume, trilinear at the default step
// Figures only; `mtfn bench drr` adds plastimatch and JSON lines.
#include "DRR/LevelVolumes.h"
#include "DRR/RayCaster.h"
#include "Geometry/CArmPose.h"
#include "Phantom/PhantomGenerator.h"

#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>
#include <string>

using namespace mtfn;

namespace {

struct Scene {
  CArmCamera full{1017, 1017, 1000.0, Vec2(0.29, 0.29)};
  Mat4 pose = Mat4::Identity();
  std::unique_ptr<LevelVolumes> levels;
};

const Scene& scene() {
  static const Scene s = [] {
    Scene sc;
    PhantomGrid g;
    g.size = {365, 280, 797};
    g.spacing = Vec3(0.8, 0.8, 0.5);
    g.supersampling = 2;
    VolumeF ct = generateTorsoPhantom(g);
    for (float& x : ct.voxels) x = std::round(x); // int16-range HU, like a CT file
    sc.pose = invertRigid(sourceToLPSFromAngles(0.0, 0.0, 600.0, ct.center()));
    sc.levels = std::make_unique<LevelVolumes>(ct, sc.full, 600.0, std::vector<int>{1, 2, 4, 8});
    return sc;
  }();
  return s;
}

enum class Config { PerLevelPlanes, PerLevelUniform, FullResDefault };

void drr(benchmark::State& state, int level, Config config) {
  const Scene& s = scene();
  const int threads = static_cast<int>(state.range(0));
  const CArmCamera cam = s.levels->camera(level);
  const AttenuationVolume& vol = config == Config::FullResDefault ? s.levels->volume(1) : s.levels->volume(level);
  RayCastOptions o;
  if (config == Config::PerLevelPlanes) o = s.levels->castOptions(level, threads);
  o.threads = threads;
  if (config == Config::PerLevelUniform) o.stepMm = std::max(s.levels->footprintMm(level), vol.minSpacing());
  const RayCastPlan plan = planRayCast(vol, cam, s.pose, o);
  cv::Mat out;
  castDrr(vol, cam, s.pose, o, out);
  for (auto _ : state) {
    castDrr(vol, cam, s.pose, o, out);
    benchmark::DoNotOptimize(out.data);
  }
  const auto& f = vol.downsampleFactor();
  state.SetLabel(std::string(raySamplingName(plan.sampling)) + " " + simdKernelName(plan.kernel) + " step " +
                 std::to_string(plan.stepMm).substr(0, 5) + " mm, volume /" + std::to_string(f[0]) + "x" +
                 std::to_string(f[1]) + "x" + std::to_string(f[2]));
  state.counters["rays_per_s"] = benchmark::Counter(static_cast<double>(cam.width()) * cam.height(),
                                                    benchmark::Counter::kIsIterationInvariantRate);
}

const int registered = [] {
  for (int level : {8, 4, 2, 1}) {
    const std::string px = std::to_string(1017 / level);
    for (auto [config, name] :
         {std::pair{Config::PerLevelPlanes, "PerLevelPlanes"}, std::pair{Config::PerLevelUniform, "PerLevelUniform"},
          std::pair{Config::FullResDefault, "FullResDefault"}}) {
      benchmark::RegisterBenchmark(("DRR/" + px + "px/" + name).c_str(),
                                   [level, config = config](benchmark::State& st) { drr(st, level, config); })
          ->Arg(1)
          ->Arg(2)
          ->ArgName("threads")
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime();
    }
  }
  return 0;
}();

} // namespace

BENCHMARK_MAIN();
