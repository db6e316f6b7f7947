#include "IO/PlusSequence.h"

#include "Core/Error.h"
#include "IO/AtomicFile.h"
#include "IO/PlusSequenceHeader.h"

#include <opencv2/core.hpp>

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>

namespace mtfn {

namespace {

[[noreturn]] void fail(const std::string& file, int line, const std::string& what) {
  throw InputError(file + ": line " + std::to_string(line) + ": " + what);
}

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return {};
  const auto b = s.find_last_not_of(" \t\r");
  return s.substr(a, b - a + 1);
}

bool endsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

/// A whole token as a number (strtod also accepts "nan"/"inf", which the caller rejects
/// where a finite value is required).
std::optional<double> toNumber(const std::string& token) {
  if (token.empty()) return std::nullopt;
  char* end = nullptr;
  const double x = std::strtod(token.c_str(), &end);
  if (end != token.c_str() + token.size()) return std::nullopt;
  return x;
}

struct MatrixField {
  Mat4 m;
  int line;
  std::string key;
};
struct StatusField {
  std::string value;
  int line;
};
struct FrameFields {
  std::optional<double> timestamp;
  int timestampLine = 0;
  std::map<std::string, MatrixField> matrices;
  std::map<std::string, StatusField> status;
  bool any = false;
};

} // namespace

size_t PlusTransformTrack::validCount() const {
  size_t n = 0;
  for (const auto& s : status) n += s == "OK";
  return n;
}

std::vector<Mat4> PlusSequence::validPoses(const std::string& name, std::vector<double>* times, int* skipped) const {
  const auto it = transforms.find(name);
  if (it == transforms.end()) {
    std::string present;
    for (const auto& [n, track] : transforms) present += (present.empty() ? "" : ", ") + n;
    throw InputError(path + ": no transform '" + name +
                     "' in the sequence (present: " + (present.empty() ? "none" : present) + ")");
  }
  std::vector<Mat4> poses;
  if (times) times->clear();
  int skip = 0;
  for (int f = 0; f < frameCount; ++f) {
    if (!it->second.valid(f)) {
      ++skip;
      continue;
    }
    poses.push_back(it->second.matrices[f]);
    if (times) times->push_back(timestamps[f]);
  }
  if (skipped) *skipped = skip;
  return poses;
}

PlusSequence readPlusSequence(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open the file (missing or unreadable)");
  return readPlusSequence(in, path);
}

PlusSequence readPlusSequence(std::istream& in, const std::string& path) {
  PlusSequence seq;
  seq.path = path;
  std::optional<int> frameCount;
  std::map<int, FrameFields> frames;
  bool sawDataFile = false;
  std::string raw;
  int lineNo = 0;
  static const std::string kPrefix = "Seq_Frame";
  while (std::getline(in, raw)) {
    ++lineNo;
    const std::string line = trim(raw);
    if (line.empty()) continue;
    const auto eq = line.find('=');
    if (eq == std::string::npos)
      fail(path, lineNo, "expected 'Key = Value' in the header, got \"" + line.substr(0, 80) + "\"");
    const std::string key = trim(line.substr(0, eq)), value = trim(line.substr(eq + 1));
    if (key == "ElementDataFile") {
      sawDataFile = true;
      break; // image data follows; never read
    }
    if (key == "DimSize") {
      std::istringstream s(value);
      std::vector<long> dims;
      for (std::string tok; s >> tok;) {
        const auto x = toNumber(tok);
        if (!x || *x < 0 || *x != std::floor(*x))
          fail(path, lineNo, "field 'DimSize': \"" + tok + "\" is not a non-negative integer");
        // Frames are counted in int; beyond that the cast would be undefined.
        if (*x > std::numeric_limits<int>::max()) fail(path, lineNo, "field 'DimSize': \"" + tok + "\" is too large");
        dims.push_back(static_cast<long>(*x));
      }
      if (dims.empty()) fail(path, lineNo, "field 'DimSize' is empty");
      frameCount = static_cast<int>(dims.back());
      continue;
    }
    if (key.compare(0, kPrefix.size(), kPrefix) != 0) continue; // other MetaImage fields
    size_t p = kPrefix.size();
    while (p < key.size() && std::isdigit(static_cast<unsigned char>(key[p]))) ++p;
    if (p == kPrefix.size() || p >= key.size() || key[p] != '_')
      fail(path, lineNo, "field '" + key + "': expected Seq_Frame<number>_<name>");
    // At most 9 digits: the index fits an int (atoi of more would be undefined).
    const std::string digits = key.substr(kPrefix.size(), p - kPrefix.size());
    if (digits.find_first_not_of('0') != std::string::npos && digits.size() - digits.find_first_not_of('0') > 9)
      fail(path, lineNo, "field '" + key + "': the frame number is too large");
    const int frame = std::atoi(digits.c_str());
    const std::string field = key.substr(p + 1);
    FrameFields& ff = frames[frame];
    ff.any = true;
    if (field == "Timestamp") {
      const auto x = toNumber(value);
      if (!x || !std::isfinite(*x)) fail(path, lineNo, "field '" + key + "': \"" + value + "\" is not a finite number");
      if (ff.timestamp) fail(path, lineNo, "field '" + key + "' appears twice");
      ff.timestamp = *x;
      ff.timestampLine = lineNo;
    } else if (endsWith(field, "TransformStatus")) {
      const std::string name = field.substr(0, field.size() - std::string("TransformStatus").size());
      if (ff.status.count(name)) fail(path, lineNo, "field '" + key + "' appears twice");
      if (value.empty()) fail(path, lineNo, "field '" + key + "' is empty (expected OK, INVALID, ...)");
      ff.status[name] = {value, lineNo};
    } else if (endsWith(field, "Transform")) {
      const std::string name = field.substr(0, field.size() - std::string("Transform").size());
      if (ff.matrices.count(name)) fail(path, lineNo, "field '" + key + "' appears twice");
      std::istringstream s(value);
      std::vector<double> v;
      for (std::string tok; s >> tok;) {
        const auto x = toNumber(tok);
        if (!x)
          fail(path, lineNo,
               "field '" + key + "': entry " + std::to_string(v.size() + 1) + " \"" + tok + "\" is not a number");
        v.push_back(*x);
      }
      if (v.size() != 16)
        fail(path, lineNo, "field '" + key + "' has " + std::to_string(v.size()) + " numbers, a 4x4 matrix needs 16");
      Mat4 M;
      for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) M(r, c) = v[4 * r + c];
      ff.matrices[name] = {M, lineNo, key};
    }
  }
  if (!sawDataFile)
    throw InputError(path + ": no 'ElementDataFile' line: not a (complete) MetaImage/Plus sequence header");
  if (!frameCount) throw InputError(path + ": missing field 'DimSize' (its last entry is the number of frames)");
  seq.frameCount = *frameCount;
  for (const auto& [f, ff] : frames)
    if (f >= seq.frameCount) {
      const int line = ff.timestamp ? ff.timestampLine : (ff.matrices.empty() ? 0 : ff.matrices.begin()->second.line);
      throw InputError(path + ": line " + std::to_string(line) + ": frame " + std::to_string(f) +
                       " is beyond DimSize's " + std::to_string(seq.frameCount) + " frames");
    }
  // Every frame must have fields; checked before the per-frame arrays are allocated, so that
  // a DimSize far beyond the frames present is this error rather than a huge allocation.
  if (frames.size() < static_cast<size_t>(seq.frameCount)) {
    int missing = 0;
    for (const auto& entry : frames) {
      if (entry.first != missing) break;
      ++missing;
    }
    char label[32];
    std::snprintf(label, sizeof label, "Seq_Frame%04d", missing);
    throw InputError(path + ": frame " + std::to_string(missing) + " is missing (no " + label +
                     "_ fields) although DimSize says " + std::to_string(seq.frameCount) + " frames");
  }
  std::vector<std::string> names;
  for (const auto& [f, ff] : frames) {
    for (const auto& [n, m] : ff.matrices) names.push_back(n);
    for (const auto& [n, s] : ff.status) names.push_back(n);
  }
  seq.timestamps.resize(seq.frameCount);
  for (const std::string& n : names) {
    PlusTransformTrack& t = seq.transforms[n];
    t.matrices.assign(seq.frameCount, Mat4::Identity());
    t.status.assign(seq.frameCount, "ABSENT");
  }
  for (int f = 0; f < seq.frameCount; ++f) {
    const auto it = frames.find(f);
    char label[32];
    std::snprintf(label, sizeof label, "Seq_Frame%04d", f);
    if (it == frames.end())
      throw InputError(path + ": frame " + std::to_string(f) + " is missing (no " + label +
                       "_ fields) although DimSize says " + std::to_string(seq.frameCount) + " frames");
    const FrameFields& ff = it->second;
    if (!ff.timestamp) throw InputError(path + ": missing field '" + label + "_Timestamp'");
    seq.timestamps[f] = *ff.timestamp;
    for (const auto& [n, m] : ff.matrices) {
      PlusTransformTrack& t = seq.transforms[n];
      t.matrices[f] = m.m;
      const auto st = ff.status.find(n);
      t.status[f] = st == ff.status.end() ? "OK" : st->second.value;
      if (t.status[f] == "OK") {
        const std::string problem = rigidTransformProblem(m.m, 1e-3);
        if (!problem.empty())
          fail(path, m.line, "field '" + m.key + "' (status OK) is not a rigid transform: " + problem);
      }
    }
  }
  return seq;
}

void writePlusSequence(const PlusSequence& seq, const std::string& path) {
  if (seq.timestamps.size() != static_cast<size_t>(seq.frameCount))
    throw InputError("cannot write " + path + ": " + std::to_string(seq.timestamps.size()) + " timestamps for " +
                     std::to_string(seq.frameCount) + " frames");
  for (const auto& [name, t] : seq.transforms)
    if (t.matrices.size() != static_cast<size_t>(seq.frameCount) || t.status.size() != t.matrices.size())
      throw InputError("cannot write " + path + ": transform '" + name +
                       "' does not have one matrix and status per frame");
  std::ostringstream s;
  writePlusHeaderTop(s, 0, 0, seq.frameCount, CV_8UC1, Vec3(1, 1, 1), false, 0);
  for (int f = 0; f < seq.frameCount; ++f) {
    std::map<std::string, std::pair<Mat4, std::string>> transforms;
    for (const auto& [name, t] : seq.transforms)
      if (t.status[f] != "ABSENT") transforms[name] = {t.matrices[f], t.status[f]};
    writePlusFrameFields(s, f, transforms, seq.timestamps[f], false);
  }
  s << "ElementDataFile = LOCAL\n";
  writeTextAtomically(path, s.str());
}

} // namespace mtfn
