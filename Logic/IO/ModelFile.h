#pragma once
// Reading a learned decomposition model (ONNX) from a file: the bytes go to the engine's
// LearnedDecomposer (Decomposition/LearnedDecomposition.h).
#include "Decomposition/LearnedDecomposition.h"

#include <string>

namespace mtfn {

/// InputError naming the file when it is missing, unreadable or not an importable model.
LearnedDecomposer readDecompositionModel(const std::string& path, const LearnedModelContract& contract = {});

} // namespace mtfn
