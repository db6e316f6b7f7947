#include "Evaluation/StudyDesigns.h"

#include "Core/Error.h"

#include <cmath>
#include <cstdio>
#include <random>

namespace mtfn {
namespace {

constexpr double kDeg = M_PI / 180;

std::string fmt(double v, int digits = 4) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}

double round2(double v) { return std::round(v * 100) / 100; }

int seedsOr(const StudyDesign& o, int full) {
  if (o.seeds < 0) throw InputError("--seeds must be >= 1");
  return o.seeds > 0 ? o.seeds : (o.full ? full : 1);
}

StudyCase baseCase(const StudyDesign& o, const std::string& experiment) {
  StudyCase c = o.base;
  c.experiment = experiment;
  return c;
}

} // namespace

std::vector<double> designGrid(const std::vector<double>& r, const std::string& option) {
  if (r.size() != 3) throw InputError(option + ": expected LO HI STEP");
  const double lo = r[0], hi = r[1], step = r[2];
  if (!std::isfinite(lo) || !std::isfinite(hi) || !std::isfinite(step))
    throw InputError(option + ": values must be finite");
  if (hi < lo) throw InputError(option + ": HI " + fmt(hi) + " is below LO " + fmt(lo));
  if (!(step > 0)) throw InputError(option + ": STEP must be > 0");
  const double n = std::floor((hi - lo) / step + 1e-9);
  if (n > 1000) throw InputError(option + ": more than 1000 grid points");
  std::vector<double> v;
  for (int i = 0; i <= int(n); ++i) v.push_back(std::round((lo + i * step) * 1e9) / 1e9);
  return v;
}

std::vector<StudyCase> angleCases(const StudyDesign& o) {
  const std::vector<double> angles =
      designGrid(o.range.empty() ? std::vector<double>{-30, 30, o.full ? 5.0 : 15.0} : o.range, "--range");
  for (double a : angles)
    if (std::abs(a) > 90) throw InputError("--range: C-arm angles must be within -90..90 deg");
  if (o.axis != "lao-rao" && o.axis != "cra-cau" && o.axis != "both")
    throw InputError("--axis '" + o.axis + "': must be lao-rao, cra-cau or both");
  const int seeds = seedsOr(o, 4);
  std::vector<StudyCase> cases;
  for (const std::string sweep : {"lao-rao", "cra-cau"}) {
    if (o.axis != "both" && o.axis != sweep) continue;
    for (double a : angles)
      for (int k = 0; k < seeds; ++k) {
        StudyCase c = baseCase(o, sweep);
        (sweep == "lao-rao" ? c.scenario.primaryDeg : c.scenario.secondaryDeg) = a;
        c.scenario.seed = o.firstSeed() + k;
        cases.push_back(c);
      }
  }
  // Reference: the AP view (or the angle nearest it) with the first seed, first sweep.
  size_t best = 0;
  for (size_t i = 0; i < cases.size(); ++i) {
    const auto& s = cases[i].scenario;
    const auto& b = cases[best].scenario;
    if (cases[i].experiment == cases[0].experiment && s.seed == o.firstSeed() &&
        std::abs(s.primaryDeg) + std::abs(s.secondaryDeg) < std::abs(b.primaryDeg) + std::abs(b.secondaryDeg))
      best = i;
  }
  cases[best].reference = true;
  return cases;
}

std::vector<StudyCase> sidCases(const StudyDesign& o) {
  const std::vector<double> sids =
      designGrid(o.range.empty() ? std::vector<double>{900, 1250, o.full ? 50.0 : 150.0} : o.range, "--range");
  for (double s : sids)
    if (s <= o.sod()) throw InputError("--range: SID " + fmt(s) + " mm must be above the SOD " + fmt(o.sod()) + " mm");
  const int seeds = seedsOr(o, 5);
  std::vector<StudyCase> cases;
  const double middle = 0.5 * (sids.front() + sids.back());
  size_t best = 0;
  for (double sid : sids)
    for (int k = 0; k < seeds; ++k) {
      StudyCase c = baseCase(o, "sid");
      c.sid = sid;
      c.scenario.seed = o.firstSeed() + k;
      if (k == 0 && std::abs(sid - middle) < std::abs(cases.empty() ? 1e300 : cases[best].sid - middle))
        best = cases.size();
      cases.push_back(c);
    }
  cases[best].reference = true;
  return cases;
}

std::vector<StudyCase> movementCases(const StudyDesign& o) {
  if (o.extent.size() != 2 || !(o.extent[0] >= 0) || !(o.extent[1] >= 0))
    throw InputError("--extent: expected two sizes >= 0 (mm)");
  if (!(o.maxRotationDeg >= 0) || o.maxRotationDeg > 45) throw InputError("--max-rotation must be within 0..45 deg");
  if (o.initFrom != "unmoved" && o.initFrom != "moved")
    throw InputError("--init-from '" + o.initFrom + "': must be unmoved or moved");
  const int n = o.count > 0 ? o.count : (o.full ? 31 : 5);
  std::mt19937_64 rng(o.firstSeed());
  std::uniform_real_distribution<double> U(-0.5, 0.5), A(0, 1);
  std::normal_distribution<double> N;
  std::vector<StudyCase> cases;
  StudyCase ref = baseCase(o, "movement-reference");
  ref.reference = true;
  cases.push_back(ref);
  for (int i = 0; i < n; ++i) {
    StudyCase c = baseCase(o, "movement");
    c.initBeforeMovement = o.initFrom == "unmoved";
    c.scenario.seed = o.firstSeed() + 1 + i;
    c.scenario.patientShift = Vec3(round2(o.extent[0] * U(rng)), 0, round2(o.extent[1] * U(rng)));
    Vec3 axis(N(rng), N(rng), N(rng));
    if (axis.norm() < 1e-9) axis = Vec3::UnitY();
    const double angle = o.maxRotationDeg * A(rng);
    const Vec3 e = eulerXYZFromRotation(Eigen::AngleAxisd(angle * kDeg, axis.normalized()).toRotationMatrix()) / kDeg;
    c.scenario.patientRotationDeg = Vec3(round2(e.x()), round2(e.y()), round2(e.z()));
    cases.push_back(c);
  }
  return cases;
}

std::vector<StudyCase> captureCases(const StudyDesign& o) {
  if (o.maxError.size() != 2 || !(o.maxError[0] >= 0) || !(o.maxError[1] >= 0) || o.maxError[1] > 90)
    throw InputError("--max-error: expected MM >= 0 and DEG within 0..90");
  const int levels = o.levels > 0 ? o.levels : (o.full ? 11 : 6);
  if (o.levels < 0 || levels > 200) throw InputError("--levels must be within 1..200");
  const int seeds = seedsOr(o, 10);
  std::vector<StudyCase> cases;
  for (int l = 0; l < levels; ++l)
    for (int k = 0; k < seeds; ++k) {
      StudyCase c = baseCase(o, "capture-range");
      const double f = levels > 1 ? double(l) / (levels - 1) : 1.0;
      c.scenario.initErrorMm = round2(f * o.maxError[0]);
      c.scenario.initErrorDeg = round2(f * o.maxError[1]);
      c.scenario.seed = o.firstSeed() + k;
      c.reference = l == 0 && k == 0;
      cases.push_back(c);
    }
  return cases;
}

std::vector<StudyCase> deepFluoroCases(const StudyDesign& o) {
  if (!(o.angleRange >= 0) || o.angleRange > 90) throw InputError("--angle-range must be within 0..90 deg");
  if (o.sidRange.size() != 2 || !(o.sidRange[0] > o.sod()) || !(o.sidRange[1] >= o.sidRange[0]))
    throw InputError("--sid-range: expected LO HI with SOD " + fmt(o.sod()) + " mm < LO <= HI");
  const int n = o.count > 0 ? o.count : (o.full ? 30 : 4);
  std::mt19937_64 rng(o.firstSeed());
  std::uniform_real_distribution<double> U(-1, 1), S(o.sidRange[0], o.sidRange[1]);
  std::vector<StudyCase> cases;
  for (int i = 0; i < n; ++i) {
    StudyCase c = baseCase(o, "deepfluoro");
    c.scenario.primaryDeg = round2(o.angleRange * U(rng));
    c.scenario.secondaryDeg = round2(o.angleRange * U(rng));
    c.sid = std::round(S(rng));
    c.scenario.seed = o.firstSeed() + i;
    c.reference = i == 0;
    c.frame = o.withFrame;
    cases.push_back(c);
  }
  return cases;
}

} // namespace mtfn
