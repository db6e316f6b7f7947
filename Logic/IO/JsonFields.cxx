#include "IO/JsonFields.h"

#include "Core/Error.h"
#include "IO/AtomicFile.h"

#include <fstream>

namespace mtfn::jsonfields {

void fail(const std::string& file, const std::string& what) { throw InputError(file + ": " + what); }

std::ifstream openInputFile(const std::string& path, std::ios::openmode mode) {
  std::ifstream in(path, mode);
  if (!in) fail(path, "cannot open the file (missing or unreadable)");
  return in;
}

json readJsonFile(const std::string& path) {
  std::ifstream in = openInputFile(path);
  return readJson(in, path);
}

json readJson(std::istream& in, const std::string& file) {
  try {
    return json::parse(in);
  } catch (const json::exception& e) {
    // parse_error, and out_of_range for a number beyond double's range ("1e400").
    fail(file, std::string("not valid JSON (") + e.what() + ")");
  }
}

void writeJsonFile(const json& j, const std::string& path) { writeTextAtomically(path, j.dump(2) + "\n"); }

const json& field(const json& j, const std::string& name, const std::string& file) {
  if (!j.is_object()) fail(file, "expected a JSON object");
  const auto it = j.find(name);
  if (it == j.end()) fail(file, "missing field '" + name + "'");
  return *it;
}

double number(const json& v, const std::string& name, const std::string& file) {
  if (!v.is_number()) fail(file, "field '" + name + "' must be a number");
  const double x = v.get<double>();
  if (!std::isfinite(x)) fail(file, "field '" + name + "' is not finite");
  return x;
}

double positive(const json& v, const std::string& name, const std::string& file) {
  const double x = number(v, name, file);
  if (x <= 0) fail(file, "field '" + name + "' must be > 0 (got " + v.dump() + ")");
  return x;
}

std::string text(const json& v, const std::string& name, const std::string& file) {
  if (!v.is_string()) fail(file, "field '" + name + "' must be a string");
  return v.get<std::string>();
}

Mat4 rigid(const json& v, const std::string& name, const std::string& file) {
  const Mat4 T = matrix<4, 4>(v, name, file);
  const std::string problem = rigidTransformProblem(T, 1e-4);
  if (!problem.empty()) fail(file, "field '" + name + "' is not a rigid transform: " + problem);
  return T;
}

} // namespace mtfn::jsonfields
