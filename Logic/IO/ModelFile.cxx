#include "IO/ModelFile.h"

#include "Core/Error.h"

#include <filesystem>
#include <fstream>
#include <iterator>

namespace mtfn {

LearnedDecomposer readDecompositionModel(const std::string& path, const LearnedModelContract& contract) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw InputError(path + ": decomposition model not found");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open the decomposition model");
  std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw InputError(path + ": cannot read the decomposition model");
  return LearnedDecomposer(bytes, contract, path);
}

} // namespace mtfn
