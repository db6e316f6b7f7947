#include "IO/CaseIO.h"

#include "Core/Error.h"
#include "IO/AtomicFile.h"
#include "IO/JsonFields.h"

#include <Eigen/SVD>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

namespace mtfn {

using nlohmann::json;

using namespace jsonfields;

namespace {


// No detector or monitor comes near; a larger claim is a corrupt file, not an image to allocate.
constexpr long kMaxImageSide = 65536;

json withFormat(const std::string& format) { return json{{"format", format}}; }

std::string layerName(Fiducial::Layer l) { return l == Fiducial::Layer::Top ? "top" : "bottom"; }

} // namespace

// ---------------------------------------------------------------- carm.json

CArmSpec readCArm(const std::string& path) {
  std::ifstream in = openInputFile(path);
  return readCArm(in, path);
}

CArmSpec readCArm(std::istream& in, const std::string& path) {
  const json j = readJson(in, path);
  CArmSpec c;
  const json& size = field(j, "image_size", path);
  if (!size.is_array() || size.size() != 2 || !isInt(size[0]) || !isInt(size[1]) || size[0].get<long>() <= 0 ||
      size[1].get<long>() <= 0 || size[0].get<long>() > kMaxImageSide || size[1].get<long>() > kMaxImageSide)
    fail(path,
         "field 'image_size' must be [W, H] with positive integers (px) of at most " + std::to_string(kMaxImageSide));
  c.width = size[0].get<int>();
  c.height = size[1].get<int>();
  c.pixelSpacing = vec<2>(field(j, "pixel_spacing", path), "pixel_spacing", path);
  if (c.pixelSpacing.minCoeff() <= 0) fail(path, "field 'pixel_spacing' must be > 0 (mm per px)");
  c.sid = positive(field(j, "sid", path), "sid", path);
  if (j.contains("principal_point")) c.principalPoint = vec<2>(j["principal_point"], "principal_point", path);
  if (j.contains("sod")) {
    c.sod = positive(j["sod"], "sod", path);
    if (*c.sod >= c.sid) fail(path, "field 'sod' must be smaller than 'sid'");
  }
  if (j.contains("angles")) {
    const json& a = j["angles"];
    c.angles = CArmSpec::Angles{number(field(a, "primary", path), "angles.primary", path),
                                number(field(a, "secondary", path), "angles.secondary", path)};
  }
  const std::string intensity = text(field(j, "intensity", path), "intensity", path);
  if (intensity == "line_integral") c.intensity = CArmSpec::Intensity::LineIntegral;
  else if (intensity == "display") c.intensity = CArmSpec::Intensity::Display;
  else fail(path, "field 'intensity' must be \"line_integral\" or \"display\" (got \"" + intensity + "\")");
  if (c.intensity == CArmSpec::Intensity::Display) {
    const json& d = field(j, "display", path);
    const std::string pol = text(field(d, "polarity", path), "display.polarity", path);
    if (pol == "attenuating_dark") c.polarity = CArmSpec::Polarity::AttenuatingDark;
    else if (pol == "attenuating_bright") c.polarity = CArmSpec::Polarity::AttenuatingBright;
    else fail(path, "field 'display.polarity' must be \"attenuating_dark\" or \"attenuating_bright\"");
    const json& i0 = field(d, "i0", path);
    if (i0.is_string()) {
      if (i0.get<std::string>() != "max") fail(path, "field 'display.i0' must be a number or \"max\"");
    } else {
      c.i0 = positive(i0, "display.i0", path);
    }
  }
  if (j.contains("flip")) {
    const std::string f = text(j["flip"], "flip", path);
    if (f == "none") c.flip = CArmSpec::Flip::None;
    else if (f == "u") c.flip = CArmSpec::Flip::U;
    else if (f == "v") c.flip = CArmSpec::Flip::V;
    else if (f == "rot180") c.flip = CArmSpec::Flip::Rot180;
    else fail(path, "field 'flip' must be one of none, u, v, rot180");
  }
  return c;
}

void writeCArm(const CArmSpec& c, const std::string& path) {
  json j = withFormat("mtfn-carm/1");
  j["image_size"] = {c.width, c.height};
  j["pixel_spacing"] = toJson(c.pixelSpacing);
  j["sid"] = c.sid;
  if (c.principalPoint) j["principal_point"] = toJson(*c.principalPoint);
  if (c.sod) j["sod"] = *c.sod;
  if (c.angles) j["angles"] = {{"primary", c.angles->primary}, {"secondary", c.angles->secondary}};
  if (c.intensity == CArmSpec::Intensity::LineIntegral) {
    j["intensity"] = "line_integral";
  } else {
    j["intensity"] = "display";
    j["display"] = {
        {"polarity", c.polarity == CArmSpec::Polarity::AttenuatingDark ? "attenuating_dark" : "attenuating_bright"}};
    if (c.i0) j["display"]["i0"] = *c.i0;
    else j["display"]["i0"] = "max";
  }
  static const char* flips[] = {"none", "u", "v", "rot180"};
  j["flip"] = flips[static_cast<int>(c.flip)];
  writeJsonFile(j, path);
}

// ---------------------------------------------------------------- frame.json

FrameDefinition readFrame(const std::string& path) {
  std::ifstream in = openInputFile(path);
  return readFrame(in, path);
}

FrameDefinition readFrame(std::istream& in, const std::string& path) {
  const json j = readJson(in, path);
  FrameDefinition f;
  if (j.contains("name")) f.name = text(j["name"], "name", path);
  const json& fids = field(j, "fiducials", path);
  if (!fids.is_array() || fids.empty()) fail(path, "field 'fiducials' must be a non-empty array");
  std::vector<int> ids;
  for (size_t i = 0; i < fids.size(); ++i) {
    const std::string at = "fiducials[" + std::to_string(i) + "]";
    Fiducial d;
    const json& id = field(fids[i], "id", path);
    if (!isInt(id)) fail(path, "field '" + at + ".id' must be an integer");
    d.id = id.get<int>();
    for (int other : ids)
      if (other == d.id) fail(path, "field '" + at + ".id': id " + std::to_string(d.id) + " appears twice");
    ids.push_back(d.id);
    const std::string layer = text(field(fids[i], "layer", path), at + ".layer", path);
    if (layer == "top") d.layer = Fiducial::Layer::Top;
    else if (layer == "bottom") d.layer = Fiducial::Layer::Bottom;
    else fail(path, "field '" + at + ".layer' must be \"top\" or \"bottom\"");
    d.center = vec<3>(field(fids[i], "center", path), at + ".center", path);
    d.diameter = positive(field(fids[i], "diameter", path), at + ".diameter", path);
    f.fiducials.push_back(d);
  }
  if (j.contains("layer_gap")) f.layerGap = positive(j["layer_gap"], "layer_gap", path);
  if (j.contains("fiducial_hu")) f.fiducialHU = number(j["fiducial_hu"], "fiducial_hu", path);
  if (j.contains("plates")) {
    const json& ps = j["plates"];
    if (!ps.is_array()) fail(path, "field 'plates' must be an array");
    for (size_t i = 0; i < ps.size(); ++i) {
      const std::string at = "plates[" + std::to_string(i) + "]";
      FrameDefinition::Plate p;
      p.material = text(field(ps[i], "material", path), at + ".material", path);
      p.center = vec<3>(field(ps[i], "center", path), at + ".center", path);
      p.size = vec<3>(field(ps[i], "size", path), at + ".size", path);
      if (p.size.minCoeff() <= 0) fail(path, "field '" + at + ".size' must be > 0 (mm)");
      p.hu = number(field(ps[i], "hu", path), at + ".hu", path);
      f.plates.push_back(p);
    }
  }
  return f;
}

void writeFrame(const FrameDefinition& f, const std::string& path) {
  json j = withFormat("mtfn-frame/1");
  if (!f.name.empty()) j["name"] = f.name;
  if (f.layerGap > 0) j["layer_gap"] = f.layerGap;
  j["fiducial_hu"] = f.fiducialHU;
  json fids = json::array();
  for (const Fiducial& d : f.fiducials)
    fids.push_back(
        {{"id", d.id}, {"layer", layerName(d.layer)}, {"center", toJson(d.center)}, {"diameter", d.diameter}});
  j["fiducials"] = fids;
  if (!f.plates.empty()) {
    json ps = json::array();
    for (const auto& p : f.plates)
      ps.push_back({{"material", p.material}, {"center", toJson(p.center)}, {"size", toJson(p.size)}, {"hu", p.hu}});
    j["plates"] = ps;
  }
  writeJsonFile(j, path);
}

// ---------------------------------------------------------------- pyramid.json

PyramidDefinition readPyramid(const std::string& path) {
  std::ifstream in = openInputFile(path);
  return readPyramid(in, path);
}

PyramidDefinition readPyramid(std::istream& in, const std::string& path) {
  const json j = readJson(in, path);
  PyramidDefinition p;
  if (j.contains("name")) p.name = text(j["name"], "name", path);
  p.sphereHU = number(field(j, "sphere_hu", path), "sphere_hu", path);
  p.bodyHU = number(field(j, "body_hu", path), "body_hu", path);
  const json& ss = field(j, "spheres", path);
  if (!ss.is_array() || ss.empty()) fail(path, "field 'spheres' must be a non-empty array");
  for (size_t i = 0; i < ss.size(); ++i) {
    const std::string at = "spheres[" + std::to_string(i) + "]";
    PyramidDefinition::Sphere s;
    const json& id = field(ss[i], "id", path);
    const json& tier = field(ss[i], "tier", path);
    if (!isInt(id) || !isInt(tier)) fail(path, "fields '" + at + ".id' and '.tier' must be integers");
    s.id = id.get<int>();
    s.tier = tier.get<int>();
    s.center = vec<3>(field(ss[i], "center", path), at + ".center", path);
    s.diameter = positive(field(ss[i], "diameter", path), at + ".diameter", path);
    p.spheres.push_back(s);
  }
  const json& st = field(j, "steps", path);
  if (!st.is_array()) fail(path, "field 'steps' must be an array");
  for (size_t i = 0; i < st.size(); ++i) {
    const std::string at = "steps[" + std::to_string(i) + "]";
    PyramidDefinition::Step s;
    s.center = vec<3>(field(st[i], "center", path), at + ".center", path);
    s.size = vec<3>(field(st[i], "size", path), at + ".size", path);
    if (s.size.minCoeff() <= 0) fail(path, "field '" + at + ".size' must be > 0 (mm)");
    p.steps.push_back(s);
  }
  return p;
}

void writePyramid(const PyramidDefinition& p, const std::string& path) {
  json j = withFormat("mtfn-pyramid/1");
  if (!p.name.empty()) j["name"] = p.name;
  j["sphere_hu"] = p.sphereHU;
  j["body_hu"] = p.bodyHU;
  json ss = json::array();
  for (const auto& s : p.spheres)
    ss.push_back({{"id", s.id}, {"tier", s.tier}, {"center", toJson(s.center)}, {"diameter", s.diameter}});
  j["spheres"] = ss;
  json st = json::array();
  for (const auto& s : p.steps) st.push_back({{"center", toJson(s.center)}, {"size", toJson(s.size)}});
  j["steps"] = st;
  writeJsonFile(j, path);
}

// ---------------------------------------------------------------- init, truth, pose

Mat4 readInitPose(const std::string& path) { return rigidField(readJsonFile(path), "PatientToFG", path); }
Mat4 readInitPose(std::istream& in, const std::string& name) {
  return rigidField(readJson(in, name), "PatientToFG", name);
}

void writeInitPose(const Mat4& T, const std::string& path) {
  json j = withFormat("mtfn-init/1");
  j["PatientToFG"] = toJson(T);
  writeJsonFile(j, path);
}

void writeCorrection(const Mat4& T, const std::string& reference, const std::string& path) {
  json j = withFormat("mtfn-correction/1");
  j["PatientToFG"] = toJson(T);
  j["reference"] = reference;
  writeJsonFile(j, path);
}

CaseTruth readTruth(const std::string& path) {
  std::ifstream in = openInputFile(path);
  return readTruth(in, path);
}

CaseTruth readTruth(std::istream& in, const std::string& path) {
  const json j = readJson(in, path);
  return {rigidField(j, "FGToSource", path), rigidField(j, "PatientToSource", path)};
}

void writeTruth(const CaseTruth& t, const std::string& path) {
  json j = withFormat("mtfn-truth/1");
  j["FGToSource"] = toJson(t.FGToSource);
  j["PatientToSource"] = toJson(t.PatientToSource);
  writeJsonFile(j, path);
}

Mat4 readPatientToSource(const std::string& path) { return rigidField(readJsonFile(path), "PatientToSource", path); }
Mat4 readFGToSource(const std::string& path) { return rigidField(readJsonFile(path), "FGToSource", path); }
Mat4 readPatientToSource(std::istream& in, const std::string& name) {
  return rigidField(readJson(in, name), "PatientToSource", name);
}
Mat4 readFGToSource(std::istream& in, const std::string& name) {
  return rigidField(readJson(in, name), "FGToSource", name);
}

// ---------------------------------------------------------------- result.json

RegistrationResult readResult(const std::string& path) {
  std::ifstream in = openInputFile(path);
  return readResult(in, path);
}

RegistrationResult readResult(std::istream& in, const std::string& path) {
  const json j = readJson(in, path);
  RegistrationResult r;
  const std::string method = text(field(j, "method", path), "method", path);
  const std::string status = text(field(j, "status", path), "status", path);
  try {
    r.method = parseMethod(method);
  } catch (const InputError& e) { fail(path, std::string("field 'method': ") + e.what()); }
  try {
    r.status = parseStatus(status);
  } catch (const InputError& e) { fail(path, std::string("field 'status': ") + e.what()); }
  if (r.status == RegistrationStatus::Cancelled)
    fail(path, "field 'status': a cancelled registration is never a result");
  if (j.contains("flags")) {
    if (!j["flags"].is_array()) fail(path, "field 'flags' must be an array of strings");
    for (const auto& f : j["flags"]) r.flags.push_back(text(f, "flags[]", path));
  }
  if (j.contains("FGToSource")) r.FGToSource = rigidField(j, "FGToSource", path);
  if (j.contains("PatientToSource")) r.PatientToSource = rigidField(j, "PatientToSource", path);
  if (j.contains("P")) {
    r.P = matrix<3, 4>(j["P"], "P", path);
    // A camera's P = K [R | t] has an invertible left 3x3; a singular one projects every
    // point onto a line (or nowhere) and would draw a wrong roadmap without complaint.
    const Eigen::JacobiSVD<Mat3> svd(r.P->leftCols<3>());
    const Vec3 sv = svd.singularValues();
    if (!(sv[2] > 1e-12 * sv[0])) fail(path, "field 'P' is singular (its left 3x3 has no inverse): not a camera");
  }
  if (j.contains("fiducials_used")) {
    if (!j["fiducials_used"].is_array()) fail(path, "field 'fiducials_used' must be an array of ids");
    for (const auto& v : j["fiducials_used"]) {
      if (!isInt(v)) fail(path, "field 'fiducials_used' must hold integer ids");
      r.fiducialsUsed.push_back(v.get<int>());
    }
  }
  if (j.contains("reprojection_rms_px"))
    r.reprojectionRmsPx = number(j["reprojection_rms_px"], "reprojection_rms_px", path);
  if (j.contains("similarity_cost")) r.similarityCost = number(j["similarity_cost"], "similarity_cost", path);
  if (j.contains("evaluations")) {
    if (!isInt(j["evaluations"])) fail(path, "field 'evaluations' must be an integer");
    r.evaluations = j["evaluations"].get<int>();
  }
  if (j.contains("seconds")) {
    if (!j["seconds"].is_object()) fail(path, "field 'seconds' must be an object of numbers");
    for (const auto& [k, v] : j["seconds"].items()) r.seconds[k] = number(v, "seconds." + k, path);
  }
  return r;
}

void writeResult(const RegistrationResult& r, const std::string& path) {
  json j = withFormat("mtfn-result/1");
  if (r.status == RegistrationStatus::Cancelled)
    throw InputError(path + ": a cancelled registration is not a result and is not written");
  j["method"] = methodName(r.method);
  j["status"] = statusName(r.status);
  j["flags"] = r.flags;
  if (r.FGToSource) j["FGToSource"] = toJson(*r.FGToSource);
  if (r.P) j["P"] = toJson(*r.P);
  if (!r.fiducialsUsed.empty()) j["fiducials_used"] = r.fiducialsUsed;
  if (r.reprojectionRmsPx) j["reprojection_rms_px"] = *r.reprojectionRmsPx;
  if (r.PatientToSource) j["PatientToSource"] = toJson(*r.PatientToSource);
  if (r.similarityCost) j["similarity_cost"] = *r.similarityCost;
  if (r.evaluations) j["evaluations"] = *r.evaluations;
  if (!r.seconds.empty()) j["seconds"] = r.seconds;
  writeJsonFile(j, path);
}

// ---------------------------------------------------------------- targets.csv

std::vector<Vec3> readTargets(const std::string& path) {
  std::ifstream in = openInputFile(path);
  return readTargets(in, path);
}

std::vector<Vec3> readTargets(std::istream& in, const std::string& path) {
  std::string line;
  if (!std::getline(in, line)) fail(path, "empty file: expected the header \"x,y,z\"");
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (line != "x,y,z") fail(path, "line 1: expected the header \"x,y,z\", got \"" + line + "\"");
  std::vector<Vec3> pts;
  for (int n = 2; std::getline(in, line); ++n) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    std::vector<std::string> cells;
    std::stringstream s(line);
    for (std::string cell; std::getline(s, cell, ',');) cells.push_back(cell);
    if (cells.size() != 3) fail(path, "line " + std::to_string(n) + ": expected 3 numbers x,y,z");
    Vec3 p;
    for (int k = 0; k < 3; ++k) {
      try {
        size_t used = 0;
        p[k] = std::stod(cells[k], &used);
        if (cells[k].find_first_not_of(" \t", used) != std::string::npos) throw std::invalid_argument(cells[k]);
      } catch (const std::exception&) {
        fail(path, "line " + std::to_string(n) + ": \"" + cells[k] + "\" is not a number");
      }
      if (!std::isfinite(p[k])) fail(path, "line " + std::to_string(n) + ": non-finite coordinate");
    }
    pts.push_back(p);
  }
  return pts;
}

void writeTargets(const std::vector<Vec3>& targets, const std::string& path) {
  std::ostringstream s;
  s.precision(10);
  s << "x,y,z\n";
  for (const Vec3& p : targets) s << p.x() << "," << p.y() << "," << p.z() << "\n";
  writeTextAtomically(path, s.str());
}

} // namespace mtfn
