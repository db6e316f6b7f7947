// The driver of a fuzz target where libFuzzer is not available (the normal GCC build, CI):
// every seed file given (files or folders), then `--mutations N` deterministic mutations of
// each (bit flips, interesting bytes, insertions, deletions, duplicated ranges, truncation),
// all through LLVMFuzzerTestOneInput. A smoke test, not a fuzzer: no coverage feedback.
// With -DMTFN_FUZZ=ON (clang) libFuzzer's own main() is linked instead of this file.
#include "FuzzTarget.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

/// xorshift64*: the mutations are the same on every run and machine.
struct Random {
  uint64_t s;
  uint64_t next() {
    s ^= s >> 12;
    s ^= s << 25;
    s ^= s >> 27;
    return s * 2685821657736338717ULL;
  }
  size_t below(size_t n) { return n ? static_cast<size_t>(next() % n) : 0; }
};

std::vector<uint8_t> mutate(std::vector<uint8_t> v, Random& r) {
  static const uint8_t interesting[] = {0,   1,   0x7f, 0x80, 0xff, '"',  '[', ']', '{',  '}', ',', ':',
                                        '-', '.', 'e',  '9',  '0',  '\n', '=', ' ', '\\', '|', 'n', 'N'};
  const int ops = 1 + static_cast<int>(r.below(4));
  for (int k = 0; k < ops; ++k) {
    const size_t n = v.size();
    switch (r.below(7)) {
      case 0:
        if (n) v[r.below(n)] ^= static_cast<uint8_t>(1u << r.below(8));
        break;
      case 1:
        if (n) v[r.below(n)] = interesting[r.below(sizeof interesting)];
        break;
      case 2: v.insert(v.begin() + static_cast<long>(r.below(n + 1)), interesting[r.below(sizeof interesting)]); break;
      case 3:
        if (n) {
          const size_t a = r.below(n), len = 1 + r.below(std::min<size_t>(n - a, 16));
          v.erase(v.begin() + static_cast<long>(a), v.begin() + static_cast<long>(a + len));
        }
        break;
      case 4:
        if (n) {
          const size_t a = r.below(n), len = 1 + r.below(std::min<size_t>(n - a, 64));
          const std::vector<uint8_t> part(v.begin() + static_cast<long>(a), v.begin() + static_cast<long>(a + len));
          v.insert(v.begin() + static_cast<long>(r.below(n + 1)), part.begin(), part.end());
        }
        break;
      case 5:
        if (n) v.resize(r.below(n));
        break;
      default:
        if (n) v[r.below(n)] = static_cast<uint8_t>(r.next());
        break;
    }
  }
  return v;
}

std::vector<uint8_t> readAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

} // namespace

int main(int argc, char** argv) {
  long mutations = 200;
  std::vector<fs::path> files;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--mutations" && i + 1 < argc) {
      mutations = std::stol(argv[++i]);
    } else if (fs::is_directory(a)) {
      for (const auto& e : fs::recursive_directory_iterator(a))
        if (e.is_regular_file()) files.push_back(e.path());
    } else if (fs::is_regular_file(a)) {
      files.push_back(a);
    } else if (!a.empty() && a[0] == '-') {
      std::cerr << "usage: " << argv[0] << " [--mutations N] SEED_FILE_OR_FOLDER...\n";
      return 1;
    } // a seed folder that is absent (../shared/data) is skipped
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) {
    std::cerr << argv[0] << ": no seed files\n";
    return 1;
  }
  long runs = 0;
  for (size_t i = 0; i < files.size(); ++i) {
    const std::vector<uint8_t> seed = readAll(files[i]);
    LLVMFuzzerTestOneInput(seed.data(), seed.size());
    Random r{0x9E3779B97F4A7C15ULL ^ (i + 1)};
    for (long m = 0; m < mutations; ++m) {
      const std::vector<uint8_t> v = mutate(seed, r);
      LLVMFuzzerTestOneInput(v.data(), v.size());
    }
    runs += 1 + mutations;
  }
  std::cout << files.size() << " seeds, " << runs << " inputs, no finding\n";
  return 0;
}
