#include "IO/PoseCsv.h"

#include "Core/Error.h"
#include "IO/AtomicFile.h"
#include "IO/PlusSequence.h"

#include <cctype>
#include <cmath>
#include <fstream>
#include <sstream>

namespace mtfn {

namespace {

std::string matrixHeader() {
  std::string h;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) h += (h.empty() ? "m" : ",m") + std::to_string(r) + std::to_string(c);
  return h;
}

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return {};
  return s.substr(a, s.find_last_not_of(" \t\r") - a + 1);
}

} // namespace

PoseTable readPoseCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open the file (missing or unreadable)");
  return readPoseCsv(in, path);
}

PoseTable readPoseCsv(std::istream& in, const std::string& path) {
  const std::string plain = matrixHeader(), timed = "timestamp," + plain;
  std::string line;
  if (!std::getline(in, line)) throw InputError(path + ": empty file: expected the header \"" + plain + "\"");
  line = trim(line);
  std::string compact;
  for (char ch : line)
    if (ch != ' ' && ch != '\t') compact += ch;
  bool hasTime;
  if (compact == plain) hasTime = false;
  else if (compact == timed) hasTime = true;
  else
    throw InputError(path + ": line 1: expected the header \"" + plain +
                     "\" (optionally preceded by \"timestamp,\"), got \"" + line.substr(0, 120) + "\"");
  const size_t columns = hasTime ? 17 : 16;
  PoseTable t;
  for (int n = 2; std::getline(in, line); ++n) {
    line = trim(line);
    if (line.empty()) continue;
    std::vector<std::string> cells;
    std::stringstream s(line);
    for (std::string cell; std::getline(s, cell, ',');) cells.push_back(trim(cell));
    if (line.back() == ',') cells.push_back("");
    if (cells.size() != columns)
      throw InputError(path + ": line " + std::to_string(n) + ": expected " + std::to_string(columns) +
                       " numbers, got " + std::to_string(cells.size()));
    std::vector<double> v(columns);
    for (size_t k = 0; k < columns; ++k) {
      const std::string name =
          hasTime ? (k == 0 ? "timestamp" : "m" + std::to_string((k - 1) / 4) + std::to_string((k - 1) % 4))
                  : "m" + std::to_string(k / 4) + std::to_string(k % 4);
      try {
        size_t used = 0;
        v[k] = std::stod(cells[k], &used);
        if (used != cells[k].size()) throw std::invalid_argument(cells[k]);
      } catch (const std::exception&) {
        throw InputError(path + ": line " + std::to_string(n) + ": column " + name + ": \"" + cells[k] +
                         "\" is not a number");
      }
      if (!std::isfinite(v[k]))
        throw InputError(path + ": line " + std::to_string(n) + ": column " + name + " is not finite");
    }
    Mat4 M;
    const size_t off = hasTime ? 1 : 0;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) M(r, c) = v[off + 4 * r + c];
    const std::string problem = rigidTransformProblem(M, 1e-3);
    if (!problem.empty())
      throw InputError(path + ": line " + std::to_string(n) + ": the pose is not a rigid transform: " + problem);
    t.poses.push_back(M);
    if (hasTime) t.timestamps.push_back(v[0]);
  }
  return t;
}

void writePoseCsv(const PoseTable& t, const std::string& path) {
  const bool hasTime = !t.timestamps.empty();
  if (hasTime && t.timestamps.size() != t.poses.size())
    throw InputError("cannot write " + path + ": " + std::to_string(t.timestamps.size()) + " timestamps for " +
                     std::to_string(t.poses.size()) + " poses");
  std::ostringstream s;
  s.precision(17);
  s << (hasTime ? "timestamp," : "") << matrixHeader() << "\n";
  for (size_t k = 0; k < t.poses.size(); ++k) {
    if (hasTime) s << t.timestamps[k] << ",";
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) s << t.poses[k](r, c) << (r == 3 && c == 3 ? "\n" : ",");
  }
  writeTextAtomically(path, s.str());
}

TrackedPoses readTrackedPoses(const std::string& path, const std::string& tool) {
  std::string lower;
  for (char ch : path) lower += static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  auto endsWith = [&](const std::string& e) {
    return lower.size() >= e.size() && lower.compare(lower.size() - e.size(), e.size(), e) == 0;
  };
  TrackedPoses t;
  if (endsWith(".mha")) {
    const PlusSequence seq = readPlusSequence(path);
    t.table.poses = seq.validPoses(tool, &t.table.timestamps, &t.skipped);
  } else if (endsWith(".csv")) {
    t.table = readPoseCsv(path);
  } else {
    throw InputError(path + ": unknown tracker file type (expected a Plus sequence .igs.mha/.seq.mha or a pose .csv)");
  }
  return t;
}

} // namespace mtfn
