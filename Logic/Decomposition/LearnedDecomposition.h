#pragma once
// The optional learned decomposition: a network (the paper used a deep adversarial one,
// whose weights are not public) run through OpenCV's DNN module from an ONNX model. The
// contract a model must meet (Docs/Decomposition.md):
//   input   one tensor, N C H W = 1 1 H W, float32: x = (L - inputOffset) / inputScale,
//           L the line-integral image; H and W multiples of sizeMultiple (the image is
//           padded by reflection to the next multiple and the output cropped back).
//   output  the first output, 1 1 H W float32 of the padded size: y with the artifact-free
//           image = y inputScale + inputOffset, or the residual = y inputScale (`output`).
//   opset   what OpenCV 4.6 imports (<= 11 is safe; Conv, Relu, Add, ... ).
// The engine takes the model's bytes; reading the file is IO's (IO/ModelFile.h).
#include "Decomposition/FluoroDecomposition.h"

#include <memory>
#include <string>
#include <vector>

namespace mtfn {

struct LearnedModelContract {
  enum class Output { ArtifactFree, Residual } output = Output::ArtifactFree;
  double inputOffset = 0, inputScale = 1;
  int sizeMultiple = 1;
};

/// "artifact-free" | "residual"; InputError for another name.
LearnedModelContract::Output parseLearnedOutput(const std::string& name);

class LearnedDecomposer {
public:
  /// Import an ONNX model from its bytes. `name` (e.g. the file) prefixes every error.
  /// Throws InputError for bytes that are no importable ONNX model or a bad contract.
  LearnedDecomposer(const std::vector<unsigned char>& onnx, const LearnedModelContract& contract, std::string name);
  ~LearnedDecomposer();
  LearnedDecomposer(LearnedDecomposer&&) noexcept;
  LearnedDecomposer& operator=(LearnedDecomposer&&) noexcept;

  /// Run the model on a line-integral image (CV_32F). The result has artifactFree and
  /// residual (input = artifactFree + residual exactly), flag "learned_model", no
  /// fiducials (detect them on the residual). InputError when the model does not take a
  /// 1x1xHxW input or gives an output of another shape (both named), or non-finite values.
  /// Not thread-safe (one network, one caller at a time).
  FluoroDecomposition decompose(const cv::Mat& lineIntegral);

  const LearnedModelContract& contract() const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

} // namespace mtfn
