#pragma once
// Reading and writing the fields of the project's JSON files, shared by every reader:
// each function names the file and the field when the value is missing or malformed
// (Docs/Formats.md), and throws InputError.
#include "Geometry/RigidTransform.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdint>
#include <fstream>
#include <istream>
#include <limits>
#include <optional>
#include <string>

namespace mtfn::jsonfields {

using nlohmann::json;

[[noreturn]] void fail(const std::string& file, const std::string& what);

/// Parse a whole file; a missing file or invalid JSON is an InputError naming it.
json readJsonFile(const std::string& path);
/// Parse a whole stream (the in-memory form of every reader; `file` names it in messages).
json readJson(std::istream& in, const std::string& file);
/// Open a file for reading; a missing or unreadable file is an InputError naming it.
std::ifstream openInputFile(const std::string& path, std::ios::openmode mode = std::ios::in);
/// Pretty-printed, atomically (temporary sibling, then rename).
void writeJsonFile(const json& j, const std::string& path);

const json& field(const json& object, const std::string& name, const std::string& file);
double number(const json& v, const std::string& name, const std::string& file);   ///< finite
double positive(const json& v, const std::string& name, const std::string& file); ///< finite, > 0
std::string text(const json& v, const std::string& name, const std::string& file);

/// Whether v is an integer that an int holds: get<int>() of a larger one would wrap (a frame
/// id of 4294967297 read as 1) rather than fail.
inline bool isInt(const json& v) {
  if (v.is_number_unsigned())
    return v.get<std::uint64_t>() <= static_cast<std::uint64_t>(std::numeric_limits<int>::max());
  if (!v.is_number_integer()) return false;
  const std::int64_t x = v.get<std::int64_t>();
  return x >= std::numeric_limits<int>::min() && x <= std::numeric_limits<int>::max();
}

template <int N>
Eigen::Matrix<double, N, 1> vec(const json& v, const std::string& name, const std::string& file) {
  if (!v.is_array() || v.size() != N)
    fail(file, "field '" + name + "' must be an array of " + std::to_string(N) + " numbers");
  Eigen::Matrix<double, N, 1> x;
  for (int i = 0; i < N; ++i) x[i] = number(v[i], name + "[" + std::to_string(i) + "]", file);
  return x;
}

template <int R, int C>
Eigen::Matrix<double, R, C> matrix(const json& v, const std::string& name, const std::string& file) {
  const std::string shape = std::to_string(R) + " rows of " + std::to_string(C) + " numbers";
  if (!v.is_array() || v.size() != R) fail(file, "field '" + name + "' must be " + shape);
  Eigen::Matrix<double, R, C> M;
  for (int r = 0; r < R; ++r) {
    if (!v[r].is_array() || v[r].size() != C) fail(file, "field '" + name + "' must be " + shape);
    for (int c = 0; c < C; ++c) {
      if (!v[r][c].is_number()) fail(file, "field '" + name + "' must be " + shape);
      M(r, c) = v[r][c].get<double>();
      if (!std::isfinite(M(r, c)))
        fail(file,
             "field '" + name + "' has a non-finite entry at [" + std::to_string(r) + "][" + std::to_string(c) + "]");
    }
  }
  return M;
}

/// A 4x4 rigid transform (tolerance 1e-4: files from other tools carry 6-8 digits).
Mat4 rigid(const json& v, const std::string& name, const std::string& file);
/// The rigid transform in field `name` of `object`.
inline Mat4 rigidField(const json& object, const std::string& name, const std::string& file) {
  return rigid(field(object, name, file), name, file);
}

template <class M>
json toJson(const M& m) {
  json rows = json::array();
  for (int r = 0; r < m.rows(); ++r) {
    json row = json::array();
    for (int c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(row);
  }
  return rows;
}
inline json toJson(const Vec2& v) { return json::array({v.x(), v.y()}); }
inline json toJson(const Vec3& v) { return json::array({v.x(), v.y(), v.z()}); }
inline json toJson(double v) { return json(v); }
/// An optional value as itself, or JSON null when absent (a reading that may be missing).
template <class T>
json toJsonOrNull(const std::optional<T>& v) {
  return v ? toJson(*v) : json();
}

} // namespace mtfn::jsonfields
