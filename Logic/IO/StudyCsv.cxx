#include "IO/StudyCsv.h"

#include "Core/Error.h"
#include "IO/AtomicFile.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace mtfn {

namespace fs = std::filesystem;

namespace {
std::string rowKey(const StudyCase& c, RegistrationMethod method) { return c.key() + "\n" + methodName(method); }
} // namespace

StudyCsv::StudyCsv(std::string path, std::string label, Log log)
    : path_(std::move(path)), label_(label.empty() ? path_ : std::move(label)) {
  if (path_.empty()) return;
  const fs::path p(path_);
  if (p.has_parent_path() && !fs::is_directory(p.parent_path()))
    throw InputError(label_ + ": folder " + p.parent_path().string() + " does not exist");
  if (!fs::exists(p)) {
    writeTextAtomically(path_, studyCsvHeader() + "\n");
    return;
  }
  std::ifstream in(path_, std::ios::binary);
  if (!in) throw InputError(label_ + ": cannot read it");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  size_t pos = 0;
  int lineNo = 0, dropped = 0;
  std::string kept, setAside;
  while (pos < text.size()) {
    const size_t nl = text.find('\n', pos);
    const bool complete = nl != std::string::npos;
    const std::string line = text.substr(pos, complete ? nl - pos : std::string::npos);
    pos = complete ? nl + 1 : text.size();
    ++lineNo;
    if (lineNo == 1) {
      if (line != studyCsvHeader())
        throw InputError(label_ +
                         ": its header is not this version's registration-experiment header; "
                         "use another file");
      kept += line + "\n";
      continue;
    }
    // A line without its newline was cut short by an interrupted run: redo that row.
    std::optional<StudyRow> row = complete ? parseStudyCsvLine(line) : std::nullopt;
    if (!row) {
      if (log)
        log(label_ + ": line " + std::to_string(lineNo) + (complete ? " does not parse" : " is half-written") +
            ", its row will be run again (the line is kept in " + path_ + ".unparsed)");
      setAside += line + "\n";
      ++dropped;
      continue;
    }
    kept += line + "\n";
    rows_.push_back(*row);
  }
  if (lineNo == 0) kept = studyCsvHeader() + "\n";
  // Take the bad lines out before appending, so the file stays one row per line; they are
  // kept aside, not lost (a row of another version's key, a damaged digit).
  if (dropped) {
    std::ofstream aside(path_ + ".unparsed", std::ios::app | std::ios::binary);
    aside << setAside;
    if (!aside) throw InputError(label_ + ": cannot write " + path_ + ".unparsed");
  }
  if (dropped || lineNo == 0) writeTextAtomically(path_, kept);
  for (const StudyRow& r : rows_) done_.insert(rowKey(r.c, r.method));
  if (log) log(label_ + ": " + std::to_string(rows_.size()) + " rows already done");
}

bool StudyCsv::done(const StudyCase& c, RegistrationMethod method) const { return done_.count(rowKey(c, method)) > 0; }

std::optional<std::pair<Mat4, std::string>> StudyCsv::correction(const std::vector<StudyCase>& cases) const {
  std::set<std::string> keys;
  for (const StudyCase& c : cases) keys.insert(c.key());
  for (const StudyRow& r : rows_)
    if (r.method == RegistrationMethod::Ours && r.correction && keys.count(r.c.key()))
      return std::make_pair(*r.correction, r.c.key());
  return std::nullopt;
}

void StudyCsv::append(const StudyRow& row) {
  rows_.push_back(row);
  done_.insert(rowKey(row.c, row.method));
  if (path_.empty()) return;
  const std::string line = studyCsvLine(row) + "\n";
  const int fd = ::open(path_.c_str(), O_WRONLY | O_APPEND);
  if (fd < 0) throw ProcessingError(label_ + ": cannot open for appending: " + std::strerror(errno));
  const ssize_t n = ::write(fd, line.data(), line.size());
  ::fsync(fd);
  ::close(fd);
  if (n != static_cast<ssize_t>(line.size())) throw ProcessingError(label_ + ": write failed");
}

} // namespace mtfn
