#include "IO/JsonFields.h"

#include "Core/Error.h"
#include "IO/AtomicFile.h"

#include <algorithm>
#include <fstream>
#include <sstream>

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
  std::stringstream text;
  text << in.rdbuf();
  const std::string s = text.str();
  try {
    return json::parse(s);
  } catch (const json::parse_error& e) {
    fail(file, std::string("not valid JSON (") + e.what() + ")");
  } catch (const json::exception& e) {
    // A number beyond double range (1e999) is an out_of_range error without a position:
    // find the token it quotes so that the message says where it is.
    const std::string what = e.what();
    const auto q = what.find('\'');
    const auto q2 = q == std::string::npos ? q : what.find('\'', q + 1);
    const auto at = q2 == std::string::npos ? q2 : s.find(what.substr(q + 1, q2 - q - 1));
    const std::string line =
        at == std::string::npos ? "" : "line " + std::to_string(1 + std::count(s.begin(), s.begin() + at, '\n')) + ": ";
    fail(file, line + "not valid JSON (" + what + ")");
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
