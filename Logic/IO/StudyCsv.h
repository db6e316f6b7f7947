#pragma once
// The registration experiments' rows in a CSV file (Evaluation/RegistrationStudy.h's line
// format): read back to resume a run, repaired when an interrupted run left a torn line,
// and appended one row at a time so that a crash loses at most the row being written.
#include "Evaluation/RegistrationStudy.h"

#include <functional>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace mtfn {

class StudyCsv {
public:
  using Log = std::function<void(const std::string&)>;

  /// Open (or create, header only) the CSV at `path`; "" keeps the rows in memory only.
  /// Lines that do not parse, and a last line without its newline (torn by an interrupted
  /// run), are moved to `path`.unparsed and their rows run again. `label` starts every
  /// message (for example the option that named the file); `log` receives the notes.
  /// InputError for a missing folder, an unreadable file or another version's header.
  explicit StudyCsv(std::string path, std::string label = {}, Log log = {});

  /// Whether the row of (case, method) is in the store.
  bool done(const StudyCase& c, RegistrationMethod method) const;
  /// Every row, those read back first, then those appended, in order.
  const std::vector<StudyRow>& rows() const { return rows_; }

  /// The pose-only correction stored with one of these cases' 'ours' row, and that case's key.
  std::optional<std::pair<Mat4, std::string>> correction(const std::vector<StudyCase>& cases) const;

  /// Append one row: one write() of the whole line, then fsync, so that a crash leaves at
  /// most a half-written last line, which the next open sets aside and redoes.
  /// ProcessingError when the file cannot be written.
  void append(const StudyRow& row);

private:
  std::string path_, label_;
  std::vector<StudyRow> rows_;
  std::set<std::string> done_;
};

} // namespace mtfn
