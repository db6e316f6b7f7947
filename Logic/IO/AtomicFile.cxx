#include "IO/AtomicFile.h"

#include "Core/Error.h"

#include <unistd.h>
#include <atomic>
#include <filesystem>
#include <fstream>

namespace mtfn {

std::string temporarySibling(const std::string& path) {
  namespace fs = std::filesystem;
  static std::atomic<unsigned> counter{0};
  const fs::path p(path);
  std::string name = p.filename().string();
  // Keep compound extensions such as .nii.gz and .igs.mha intact.
  const auto dot = name.find('.');
  const std::string stem = dot == std::string::npos ? name : name.substr(0, dot);
  const std::string ext = dot == std::string::npos ? "" : name.substr(dot);
  const std::string tmp = "." + stem + ".tmp" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + ext;
  return (p.parent_path() / tmp).string();
}

void writeAtomically(const std::string& path, const std::function<void(const std::string&)>& write) {
  namespace fs = std::filesystem;
  const std::string tmp = temporarySibling(path);
  try {
    write(tmp);
    fs::rename(tmp, path);
  } catch (const fs::filesystem_error& e) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw InputError("cannot write " + path + ": " + e.code().message());
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
}

void writeTextAtomically(const std::string& path, const std::string& text) {
  writeAtomically(path, [&](const std::string& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw InputError("cannot write " + path + ": the folder does not exist or is not writable");
    out << text;
    out.close();
    if (!out) throw InputError("cannot write " + path + ": write failed (disk full?)");
  });
}

} // namespace mtfn
