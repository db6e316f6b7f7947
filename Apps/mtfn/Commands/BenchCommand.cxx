// mtfn bench drr: DRR speed on the paper's geometry, the engine against plastimatch drr
// in the same run (Docs/Formats.md "Benchmark JSON lines"). Figures only, never pass/fail.
//
// What is timed: castDrr on data resident in memory (the attenuation volumes are prepared
// once beforehand, as the registration does); plastimatch's figure is its own "Total time"
// line for one image, which excludes reading the volume.
#include "BenchSupport.h"
#include "CommandSupport.h"

#include "Core/Error.h"
#include "DRR/LevelVolumes.h"
#include "DRR/RayCaster.h"
#include "Geometry/CArmPose.h"
#include "IO/VolumeIO.h"

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

namespace mtfn::cli {
namespace {

struct BenchDrrOptions {
  std::string ct;
  bool json = false;
  int threads = -1; // -1: 1 and 2
  bool quick = false;
  bool noPlastimatch = false;
  std::string kernel = "auto";
};

bool integralInt16(const VolumeF& v) {
  return std::all_of(v.voxels.begin(), v.voxels.end(),
                     [](float x) { return x == std::round(x) && x >= -32768.0f && x <= 32767.0f; });
}

bool havePlastimatch() { return std::system("command -v plastimatch >/dev/null 2>&1") == 0; }

struct PlastimatchRun {
  double ms = -1;    ///< its own "Total time", < 0 when it failed
  double rssMb = -1; ///< its peak RSS from GNU time, < 0 when /usr/bin/time is absent
};

/// One `plastimatch drr` run with our camera and pose (geometry mapping as in
/// Testing/Cxx/TestDRRPlastimatch.cxx). Its peak RSS comes from /usr/bin/time when that
/// exists: getrusage(RUSAGE_CHILDREN) would report this process's RSS, which a forked
/// child inherits until it executes plastimatch.
PlastimatchRun runPlastimatch(const std::string& mha, const CArmCamera& cam, const Mat4& patientToSource,
                              const std::string& algorithm, int threads, const std::filesystem::path& dir) {
  const Mat4 toPatient = invertRigid(patientToSource);
  const Vec3 src = toPatient.topRightCorner<3, 1>();
  const Vec3 yS = toPatient.block<3, 1>(0, 1), zS = toPatient.block<3, 1>(0, 2);
  const double sad = 600.0;
  const Vec3 iso = src + sad * zS;
  const std::string log = (dir / "plastimatch.log").string(), rss = (dir / "rss.txt").string();
  const bool gnuTime = std::filesystem::exists("/usr/bin/time");
  std::ostringstream cmd;
  cmd.precision(12);
  cmd << "OMP_NUM_THREADS=" << threads << " ";
  if (gnuTime) cmd << "/usr/bin/time -f %M -o '" << rss << "' ";
  cmd << "plastimatch drr -t raw -i " << algorithm << " -r \"" << cam.width() << " " << cam.height() << "\" -z \""
      << cam.width() * cam.pixelSpacing().x() << " " << cam.height() * cam.pixelSpacing().y() << "\" -c \""
      << cam.principalPoint().x() << " " << cam.principalPoint().y() << "\" --sad " << sad << " --sid " << cam.sid()
      << " -o \"" << iso.x() << " " << iso.y() << " " << iso.z() << "\" -n \"" << -zS.x() << " " << -zS.y() << " "
      << -zS.z() << "\" --vup \"" << -yS.x() << " " << -yS.y() << " " << -yS.z() << "\" -O '" << (dir / "pl").string()
      << "' '" << mha << "' > '" << log << "' 2>&1";
  PlastimatchRun run;
  if (std::system(cmd.str().c_str()) != 0) return run;
  std::ifstream in(log);
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("Total time:", 0) == 0) run.ms = 1e3 * std::atof(line.c_str() + 11);
  if (gnuTime) {
    double kb = -1;
    if (std::ifstream(rss) >> kb) run.rssMb = kb / 1024.0;
  }
  return run;
}

struct Row {
  int level = 0;
  CArmCamera cam;
  std::string impl, config, sampling, kernel;
  int threads = 0;
  Stats stats;
  double stepMm = 0, rssMb = 0, ratio = 0, volumesMb = 0;
  double rmsVsReference = -1; ///< relative RMS against the block-averaged reference DRR
  std::array<int, 3> factor{1, 1, 1};
};

void emit(const Row& r, bool json) {
  if (json) {
    nlohmann::json j;
    j["name"] = "drr_level" + std::to_string(r.level);
    j["impl"] = r.impl;
    j["threads"] = r.threads;
    j["median_ms"] = r.stats.median;
    j["p90_ms"] = r.stats.p90;
    if (r.rssMb >= 0) j["peak_rss_mb"] = r.rssMb;
    else j["peak_rss_mb"] = nullptr;
    j["detector"] = {r.cam.width(), r.cam.height()};
    j["level"] = r.level;
    j["repetitions"] = r.stats.n;
    if (r.impl == "mtfn") {
      j["config"] = r.config;
      j["sampling"] = r.sampling;
      j["kernel"] = r.kernel;
      j["step_mm"] = r.stepMm;
      j["downsample"] = r.factor;
      j["per_level_volume"] = r.factor != std::array<int, 3>{1, 1, 1};
      j["attenuation_volumes_mb"] = r.volumesMb;
      j["rms_vs_reference"] = r.rmsVsReference;
    } else {
      j["timing"] = "plastimatch's own 'Total time' for one image (volume reading excluded)";
      j["ratio_to_mtfn"] = r.ratio;
    }
    std::cout << j.dump() << std::endl;
    return;
  }
  char f[32] = "-";
  if (r.impl == "mtfn") std::snprintf(f, sizeof f, "%dx%dx%d", r.factor[0], r.factor[1], r.factor[2]);
  char step[16] = "-";
  if (r.impl == "mtfn") std::snprintf(step, sizeof step, "%.3f", r.stepMm);
  char ratio[16] = "";
  if (r.ratio > 0) std::snprintf(ratio, sizeof ratio, "%.1fx", r.ratio);
  char acc[16] = "-";
  if (r.rmsVsReference >= 0) std::snprintf(acc, sizeof acc, "%.2f%%", 100.0 * r.rmsVsReference);
  char rss[16] = "?";
  if (r.rssMb >= 0) std::snprintf(rss, sizeof rss, "%.0f", r.rssMb);
  std::printf("%5d  %4dx%-4d  %-19s  %-24s  %-12s  %-6s  %7s  %8s  %2d  %9.2f  %9.2f  %8s  %7s  %s\n", r.level,
              r.cam.width(), r.cam.height(), r.impl.c_str(), r.config.c_str(), r.sampling.c_str(), r.kernel.c_str(),
              step, f, r.threads, r.stats.median, r.stats.p90, rss, acc, ratio);
  std::fflush(stdout);
}

// ---- Set-up: the CT, its copy for plastimatch, the attenuation volumes, the reference ----

/// What every timed row shares: the paper's geometry, the volumes resident in memory and
/// the accuracy reference.
struct DrrBench {
  /// The paper's geometry: SID 1000 mm, source 600 mm from the volume centre (AP), 1017^2
  /// detector of 0.29 mm; levels 1, 2, 4, 8 (1017, 508, 254, 127 px).
  CArmCamera full{1017, 1017, 1000.0, Vec2(0.29, 0.29)};
  double sod = 600.0;
  std::vector<int> levels{8, 4, 2, 1};
  Mat4 pose = Mat4::Identity();
  std::unique_ptr<LevelVolumes> lv;
  double volumesMb = 0;
  /// The level-1 DRR through the full-resolution CT at half the default step.
  cv::Mat reference;
  bool withPlastimatch = false;
  std::filesystem::path tmp; ///< plastimatch's private folder
  std::string mha;           ///< the CT as plastimatch reads it
};

DrrBench setUpDrrBench(const BenchDrrOptions& o) {
  DrrBench b;
  VolumeF ct;
  std::string what;
  if (o.ct.empty()) {
    ScopedTimer t("torso phantom 365x280x797, 0.8x0.8x0.5 mm");
    ct = paperPhantom();
    what = "torso phantom (generateTorsoPhantom)";
  } else {
    ScopedTimer t("read CT " + o.ct);
    ct = readVolume(o.ct);
    what = o.ct;
  }
  b.pose = invertRigid(sourceToLPSFromAngles(0.0, 0.0, b.sod, ct.center()));

  // plastimatch reads the CT from a file: an int16 MHA in a private temporary folder,
  // written before the engine's volumes exist so the two do not add to the peak RSS.
  b.withPlastimatch = !o.noPlastimatch && havePlastimatch();
  b.tmp = std::filesystem::temp_directory_path() / ("mtfn_bench_drr_" + std::to_string(::getpid()));
  if (b.withPlastimatch) {
    std::filesystem::create_directories(b.tmp);
    b.mha = (b.tmp / "ct.mha").string();
    ScopedTimer t("write " + b.mha + " for plastimatch");
    writeVolume(ct, b.mha, integralInt16(ct) ? VoxelType::Int16 : VoxelType::Float32, false);
    if (!ct.direction.isIdentity(1e-9)) log("note: plastimatch ignores the CT's direction matrix");
  } else if (!o.noPlastimatch) {
    log("plastimatch is not on PATH: its rows are left out");
  }

  {
    ScopedTimer t("attenuation volumes for levels 1, 2, 4, 8 (prepared once)");
    b.lv = std::make_unique<LevelVolumes>(ct, b.full, b.sod, b.levels);
  }
  b.volumesMb = b.lv->memoryBytes() / (1024.0 * 1024.0);
  log("volume: " + what + ", " + std::to_string(ct.size[0]) + "x" + std::to_string(ct.size[1]) + "x" +
      std::to_string(ct.size[2]) + "; attenuation volumes hold " + std::to_string(static_cast<int>(b.volumesMb)) +
      " MiB; peak RSS includes the CT held while they were prepared");
  ct = VolumeF(); // the engine needs only the attenuation volumes from here on
  log("timing castDrr alone (volumes resident in memory, output buffer reused), after one warm-up call");

  {
    ScopedTimer t("reference DRR (level 1, full resolution, step 0.25 mm)");
    RayCastOptions r;
    r.stepMm = 0.5 * b.lv->volume(1).minSpacing();
    b.reference = castDrr(b.lv->volume(1), b.full, b.pose, r);
  }
  return b;
}

/// Relative RMS of a level-k DRR against the reference block-averaged to level k, the way a
/// level's fixed image is made (Docs/Conventions.md "Levels").
double rmsVsReference(const DrrBench& b, const cv::Mat& img, int k) {
  const cv::Mat crop = b.reference(cv::Rect(0, 0, img.cols * k, img.rows * k));
  cv::Mat avg;
  cv::resize(crop, avg, img.size(), 0, 0, cv::INTER_AREA); // exact k x k block means
  const cv::Mat d = img - avg;
  return std::sqrt(d.dot(d) / avg.dot(avg));
}

// ---- Time: one configuration at one level, or one plastimatch run ----

/// A ray-casting configuration of the engine at one level.
struct CastConfig {
  std::string name;
  const AttenuationVolume* vol;
  RayCastOptions opt;
};

/// The configurations at level k: the registration's (per-level volume, voxel planes)
/// first, then a step of about the pixel footprint, then the full-resolution volume.
std::vector<CastConfig> castConfigs(const DrrBench& b, int k, int threads, SimdKernel kernel) {
  const AttenuationVolume& coarse = b.lv->volume(k);
  std::vector<CastConfig> configs;
  configs.push_back({"per-level,voxel-planes", &coarse, b.lv->castOptions(k, threads)});
  RayCastOptions u;
  u.threads = threads;
  u.stepMm = std::max(b.lv->footprintMm(k), coarse.minSpacing());
  configs.push_back({"per-level,step~footprint", &coarse, u});
  RayCastOptions d;
  d.threads = threads;
  configs.push_back({"full-res,default-step", &b.lv->volume(1), d});
  for (CastConfig& c : configs) c.opt.kernel = kernel;
  return configs;
}

/// castDrr of one configuration, one warm-up call then `reps` timed calls into `out`.
Row timeCast(const DrrBench& b, const CastConfig& c, int k, int threads, int reps, cv::Mat& out) {
  const CArmCamera cam = b.lv->camera(k);
  const RayCastPlan plan = planRayCast(*c.vol, cam, b.pose, c.opt);
  castDrr(*c.vol, cam, b.pose, c.opt, out); // warm-up
  std::vector<double> ms;
  for (int r = 0; r < reps; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    castDrr(*c.vol, cam, b.pose, c.opt, out);
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  Row row;
  row.level = k;
  row.cam = cam;
  row.impl = "mtfn";
  row.config = c.name;
  row.sampling = raySamplingName(plan.sampling);
  row.kernel = simdKernelName(plan.kernel);
  row.threads = threads;
  row.stats = summarise(ms);
  row.stepMm = plan.stepMm;
  row.rssMb = peakRssMb();
  row.factor = c.vol->downsampleFactor();
  row.volumesMb = b.volumesMb;
  row.rmsVsReference = rmsVsReference(b, out, k);
  return row;
}

/// One plastimatch run at level k as a row beside the engine's `oursMs`; nullopt when it failed.
std::optional<Row> timePlastimatch(const DrrBench& b, const std::string& alg, int k, int threads, double oursMs) {
  const CArmCamera cam = b.lv->camera(k);
  const PlastimatchRun run = runPlastimatch(b.mha, cam, b.pose, alg, threads, b.tmp);
  if (run.ms < 0) {
    log("plastimatch drr -i " + alg + " failed; see " + (b.tmp / "plastimatch.log").string());
    return std::nullopt;
  }
  Row row;
  row.level = k;
  row.cam = cam;
  row.impl = "plastimatch-" + alg;
  row.config = "single run";
  row.threads = threads;
  row.stats = summarise({run.ms});
  row.rssMb = run.rssMb;
  row.ratio = run.ms / oursMs;
  return row;
}

// ---- The benchmark: set up, then each thread count, level and configuration, printed as timed ----

void runBenchDrr(const BenchDrrOptions& o) {
  const SimdKernel kernel = o.kernel == "scalar"   ? SimdKernel::Scalar
                            : o.kernel == "avx2"   ? SimdKernel::AVX2
                            : o.kernel == "avx512" ? SimdKernel::AVX512
                                                   : SimdKernel::Auto;
  const DrrBench b = setUpDrrBench(o);
  const std::vector<int> threadList = o.threads >= 0 ? std::vector<int>{o.threads} : std::vector<int>{1, 2};
  auto reps = [&](int level) {
    const int r = level == 8 ? 50 : level == 4 ? 30 : level == 2 ? 10 : 5;
    return o.quick ? std::max(2, r / 5) : r;
  };
  if (!o.json)
    std::printf(
        "level  detector   impl                 config                    sampling      kernel  step_mm  "
        "downsamp  th  median_ms     p90_ms    rss_mb  vs_ref  plastimatch/mtfn\n");
  if (!simdKernelSupported(kernel)) throw InputError("this CPU cannot run the " + o.kernel + " kernel");
  cv::Mat out;
  for (int threads : threadList) {
    for (int k : b.levels) {
      double oursMs = 0;
      for (const CastConfig& c : castConfigs(b, k, threads, kernel)) {
        const Row row = timeCast(b, c, k, threads, reps(k), out);
        if (oursMs == 0) oursMs = row.stats.median; // the first configuration is the registration's
        emit(row, o.json);
      }
      if (!b.withPlastimatch || (o.quick && k < 4)) continue;
      for (const std::string alg : {"exact", "uniform"})
        if (const std::optional<Row> row = timePlastimatch(b, alg, k, threads, oursMs)) emit(*row, o.json);
    }
  }
  if (b.withPlastimatch) {
    std::error_code ec;
    std::filesystem::remove_all(b.tmp, ec);
  }
}

void addBenchCommand(CLI::App& app) {
  auto* bench = app.add_subcommand("bench", "Benchmarks: print speed and memory figures (never pass/fail)");
  bench->require_subcommand(1);
  auto o = std::make_shared<BenchDrrOptions>();
  auto* drr = bench->add_subcommand(
      "drr",
      "DRR ray casting at levels 8, 4, 2, 1 of a 1017^2, 0.29 mm detector (SID 1000, source 600 mm from "
      "the CT centre), 1 and 2 threads, against plastimatch drr -i exact / uniform in the same run");
  drr->add_option("--ct", o->ct, "CT to use (default: the torso phantom on a 365x280x797, 0.8x0.8x0.5 mm grid)")
      ->check(CLI::ExistingPath);
  drr->add_flag("--json", o->json, "One JSON object per line on stdout (Docs/Formats.md); logs on stderr");
  drr->add_option("--threads", o->threads, "Only this thread count (default: 1 and 2)")->check(CLI::PositiveNumber);
  drr->add_flag("--quick", o->quick, "Fewer repetitions; plastimatch at levels 8 and 4 only");
  drr->add_flag("--no-plastimatch", o->noPlastimatch, "Leave plastimatch out");
  drr->add_option("--kernel", o->kernel, "Inner loop of the ray caster")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "scalar", "avx2", "avx512"}));
  drr->callback([o] { runBenchDrr(*o); });
  addRegisteredSubcommands(*bench, "bench"); // benchmarks in files of their own
}

const CommandRegistration reg{"bench", &addBenchCommand};
} // namespace
} // namespace mtfn::cli
