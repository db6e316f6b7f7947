#include "IO/DetachedWrite.h"

#include "Core/Error.h"
#include "IO/AtomicFile.h"

#include <filesystem>

namespace mtfn {

void writeDetachedAtomically(const std::string& path, const std::function<void(const std::string&)>& write) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  const fs::path folder = target.parent_path();
  const fs::path scratch = temporarySibling(path);
  const fs::path header = scratch / target.filename();
  try {
    fs::create_directory(scratch);
    write(header.string());
    for (const auto& entry : fs::directory_iterator(scratch)) {
      if (entry.path().filename() != target.filename()) fs::rename(entry.path(), folder / entry.path().filename());
    }
    fs::rename(header, target);
    fs::remove(scratch);
  } catch (const fs::filesystem_error& e) {
    std::error_code ec;
    fs::remove_all(scratch, ec);
    throw InputError("cannot write " + path + ": " + e.code().message());
  } catch (...) {
    std::error_code ec;
    fs::remove_all(scratch, ec);
    throw;
  }
}

} // namespace mtfn
