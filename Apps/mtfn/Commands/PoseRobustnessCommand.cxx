// mtfn experiment pose-robustness: the C-arm pose on random valid frame layouts, random
// C-arm geometries and the varied simulator (Evaluation/PoseRobustness.h); one CSV row per
// view, resumable (rows already in --csv are not run again); a summary on stdout
// (Docs/Experiments-Pose.md "Pose robustness").
#include "CommandSupport.h"

#include "Core/Error.h"
#include "Evaluation/PoseRobustness.h"
#include "IO/CaseIO.h"
#include "IO/VolumeIO.h"
#include "Phantom/PhantomGenerator.h"

#include <unistd.h>
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

namespace mtfn::cli {
namespace {

struct RobustnessOptions {
  PoseRobustnessOptions study;
  std::string csv, ct;
  bool torso = false;
  bool noVariations = false;
  int limit = 0; ///< run at most this many new views (0: all), to run a study in pieces
};

/// The keys of the complete rows already in the CSV; a torn last line (an interrupted run)
/// is cut off so that its row runs again.
std::set<std::string> resume(const std::string& path) {
  std::set<std::string> keys;
  std::ifstream in(path, std::ios::binary);
  if (!in) return keys;
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  size_t pos = 0, keep = 0;
  bool first = true;
  while (pos < text.size()) {
    const size_t nl = text.find('\n', pos);
    if (nl == std::string::npos) break; // torn
    const std::string line = text.substr(pos, nl - pos);
    if (first) {
      if (line != poseRobustnessCsvHeader())
        throw InputError("--csv " + path + ": not this version's pose-robustness header; use another file");
      first = false;
    } else {
      keys.insert(line.substr(0, line.find(',')));
    }
    pos = keep = nl + 1;
  }
  if (keep < text.size()) {
    log("--csv " + path + ": a torn last line (interrupted run) is dropped and its row runs again");
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << text.substr(0, keep);
  }
  return keys;
}

void appendLine(const std::string& path, const std::string& line) {
  std::FILE* f = std::fopen(path.c_str(), "ab");
  if (!f) throw ProcessingError("--csv " + path + ": cannot append");
  const std::string l = line + "\n";
  const bool ok = std::fwrite(l.data(), 1, l.size(), f) == l.size() && std::fflush(f) == 0 && fsync(fileno(f)) == 0;
  std::fclose(f);
  if (!ok) throw ProcessingError("--csv " + path + ": write failed");
}

/// What the summary needs of one row, from this run or read back from the CSV.
struct SummaryRow {
  bool mirrored = false;
  std::string status, reason;
  int inView = 0, correct = 0, wrong = 0;
  double rotationDeg = -1, translationMm = -1, seconds = 0;
};

SummaryRow summaryRow(const PoseRobustnessRow& r) {
  return {r.c.mirrored,         r.status, r.reason, r.inView, r.correct, r.wrong, r.rotationErrorDeg,
          r.translationErrorMm, r.seconds};
}

/// Every complete row of the CSV (a resumed study's whole set), by the header's column names.
std::vector<SummaryRow> readSummaryRows(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::vector<SummaryRow> rows;
  if (!std::getline(in, line)) return rows;
  std::vector<std::string> names;
  for (size_t a = 0, b; a <= line.size(); a = b + 1) {
    b = line.find(',', a);
    if (b == std::string::npos) b = line.size();
    names.push_back(line.substr(a, b - a));
  }
  auto col = [&](const std::string& n) {
    const auto it = std::find(names.begin(), names.end(), n);
    if (it == names.end()) throw InputError("--csv " + path + ": no column " + n);
    return size_t(it - names.begin());
  };
  const size_t cm = col("mirrored"), cs = col("status"), ci = col("in_view"), cc = col("correct"), cw = col("wrong"),
               cr = col("rotation_deg"), ct = col("translation_mm"), cx = col("seconds");
  while (std::getline(in, line)) {
    const size_t quote = line.find('"');
    std::vector<std::string> f;
    const std::string head = line.substr(0, quote == std::string::npos ? line.size() : quote);
    for (size_t a = 0, b; a < head.size(); a = b + 1) {
      b = head.find(',', a);
      if (b == std::string::npos) b = head.size();
      f.push_back(head.substr(a, b - a));
    }
    if (f.size() + 1 < names.size()) continue;
    SummaryRow r;
    r.mirrored = f[cm] == "1";
    r.status = f[cs];
    r.inView = std::stoi(f[ci]);
    r.correct = std::stoi(f[cc]);
    r.wrong = std::stoi(f[cw]);
    r.rotationDeg = std::stod(f[cr]);
    r.translationMm = std::stod(f[ct]);
    r.seconds = std::stod(f[cx]);
    if (quote != std::string::npos) r.reason = line.substr(quote + 1, line.size() - quote - 2);
    rows.push_back(r);
  }
  return rows;
}

/// The refusal's kind, for counting: its first words up to a number or a colon.
std::string refusalKind(const std::string& reason) {
  if (reason.find("mirrored") != std::string::npos) return "mirrored";
  if (reason.find("one plane") != std::string::npos) return "flat (one plane)";
  if (reason.find("ambiguous") != std::string::npos) return "ambiguous";
  if (reason.find("consistent") != std::string::npos) return "< 6 consistent";
  if (reason.find("fiducials matched") != std::string::npos) return "too few matched";
  return reason.substr(0, 40);
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return -1;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, size_t(q * (v.size() - 1) + 0.5))];
}

void run(RobustnessOptions o) {
  o.study.variations = !o.noVariations;
  const FrameDefinition like = readFrame(resourcesDir() + "/Frames/MountingFrame19.frame.json");
  VolumeF patient = VolumeF({4, 4, 4}, Vec3(1, 1, 1), Vec3(-1.5, -1.5, -1.5), Mat3::Identity(), -1000.0f);
  std::string patientName = "air (frame only)";
  if (!o.ct.empty()) {
    patient = readVolume(o.ct);
    patientName = o.ct;
  } else if (o.torso) {
    PhantomGrid g;
    g.size = {183, 140, 200};
    g.spacing = Vec3(1.6, 1.6, 2.0);
    patient = generateTorsoPhantom(g);
    patientName = "torso phantom 183x140x200 @ 1.6x1.6x2";
  }
  std::set<std::string> done;
  if (!o.csv.empty()) {
    std::error_code ec;
    const bool fresh = !std::filesystem::exists(o.csv) || std::filesystem::file_size(o.csv, ec) == 0;
    if (fresh) appendLine(o.csv, poseRobustnessCsvHeader());
    else done = resume(o.csv);
  }
  const std::vector<PoseRobustnessCase> cases = poseRobustnessDesign(o.study);
  std::map<std::pair<int, long>, FrameDefinition> layouts;
  std::vector<PoseRobustnessRow> rows;
  for (const PoseRobustnessCase& c : cases) {
    if (done.count(c.key())) continue;
    if (o.limit > 0 && int(rows.size()) >= o.limit) break;
    const auto id = std::make_pair(c.layout, std::lround(c.sphereDiameter * 1000));
    if (!layouts.count(id)) layouts[id] = poseRobustnessLayout(o.study, c.layout, c.sphereDiameter, like);
    const PoseRobustnessRow r = runPoseRobustnessCase(c, layouts[id], patient, o.study);
    log(r.key + ": " + r.status + ", " + std::to_string(r.matched) + " matched of " + std::to_string(r.inView) +
        " in view, " + std::to_string(r.wrong) + " wrong" +
        (r.reason.empty() ? "" : " (" + r.reason.substr(0, 120) + ")"));
    if (!o.csv.empty()) appendLine(o.csv, poseRobustnessCsvLine(r));
    rows.push_back(r);
  }
  // Summary of every row: the whole CSV when there is one (a study run in pieces), else this run's.
  std::vector<SummaryRow> all;
  if (!o.csv.empty()) all = readSummaryRows(o.csv);
  else
    for (const auto& r : rows) all.push_back(summaryRow(r));
  int posed = 0, refused = 0, mirroredOk = 0, mirrored = 0, wrong = 0, eight = 0, eightPosed = 0, matched = 0,
      inView = 0, within = 0, failed = 0;
  std::map<std::string, int> refusals;
  std::vector<double> rot, trans, secs;
  for (const auto& r : all) {
    wrong += r.wrong;
    if (r.mirrored) {
      ++mirrored;
      mirroredOk += r.status == "mirrored";
      continue;
    }
    const bool has = r.status == "ok" || r.status == "flagged";
    posed += has;
    refused += !has;
    failed += r.status == "failed";
    if (!has) ++refusals[refusalKind(r.reason)];
    if (r.inView >= 8) {
      ++eight;
      eightPosed += has;
    }
    if (has) {
      matched += r.correct;
      inView += r.inView;
      rot.push_back(r.rotationDeg);
      trans.push_back(r.translationMm);
      within += r.rotationDeg <= 0.5 && r.translationMm <= 1.0;
    }
    secs.push_back(r.seconds);
  }
  std::printf(
      "pose-robustness: %zu views run now, %zu rows summarised (%zu in the design), %d layouts x %d views, patient %s, "
      "%g photons nominal, variations %s\n",
      rows.size(), all.size(), cases.size(), o.study.layouts, o.study.viewsPerLayout, patientName.c_str(),
      o.study.photons, o.study.variations ? "on" : "off");
  std::printf(
      "  posed %d of %zu unmirrored views (no pose %d, of which errors %d); with >= 8 in view: %d of %d posed\n", posed,
      all.size() - mirrored, refused, failed, eightPosed, eight);
  for (const auto& [kind, n] : refusals) std::printf("    no pose: %d %s\n", n, kind.c_str());
  std::printf("  mirrored views reported as mirrored: %d of %d; wrong labels: %d\n", mirroredOk, mirrored, wrong);
  std::printf("  matched (right) vs in view over posed views: %d of %d (%.1f%%)\n", matched, inView,
              inView ? 100.0 * matched / inView : 0.0);
  std::printf(
      "  T_FG^Source error: rotation median %.3f, p99 %.3f, max %.3f deg; translation median %.3f, p99 %.3f, max "
      "%.3f mm; within 0.5 deg and 1 mm: %d of %d\n",
      quantile(rot, 0.5), quantile(rot, 0.99), quantile(rot, 1), quantile(trans, 0.5), quantile(trans, 0.99),
      quantile(trans, 1), within, posed);
  std::printf("  time per view (detect + match + DLT + PnP): median %.1f ms, p90 %.1f ms, max %.1f ms\n",
              1e3 * quantile(secs, 0.5), 1e3 * quantile(secs, 0.9), 1e3 * quantile(secs, 1));
}

void addPoseRobustness(CLI::App& parent) {
  auto o = std::make_shared<RobustnessOptions>();
  auto* sub = parent.add_subcommand("pose-robustness",
                                    "C-arm pose on random valid layouts, geometries and simulator "
                                    "variations (one CSV row per view; resumable)");
  sub->add_option("--layouts", o->study.layouts, "Random valid layouts (the study: 50)")->capture_default_str();
  sub->add_option("--views", o->study.viewsPerLayout, "Views per layout (the study: 20)")->capture_default_str();
  sub->add_option("--seed", o->study.seed, "Seed of the design and the noise")->capture_default_str();
  sub->add_option("--photons", o->study.photons, "Nominal photons per pixel (before dose control)")
      ->capture_default_str();
  sub->add_option("--mirrored-every", o->study.mirroredEvery, "Every n-th view stored mirrored (0: none)")
      ->capture_default_str();
  sub->add_option("--csv", o->csv, "CSV of rows; rows already in it are not run again");
  sub->add_option("--ct", o->ct, "Patient CT (HU); default air (the frame alone)")->check(CLI::ExistingFile);
  sub->add_flag("--torso", o->torso, "The digital torso phantom (183x140x200 at 1.6x1.6x2 mm) as the patient");
  sub->add_flag("--no-variations", o->noVariations,
                "The default simulator (bundled coil loops, aluminium, no scatter/MTF)");
  sub->add_option("--threads", o->study.threads, "Threads (0 = all cores)");
  sub->add_option("--limit", o->limit,
                  "Run at most this many new views, then summarise (with --csv: a study in pieces)");
  sub->callback([o] { run(*o); });
}

const SubcommandRegistration reg{"experiment", "pose-robustness", &addPoseRobustness};
} // namespace
} // namespace mtfn::cli
