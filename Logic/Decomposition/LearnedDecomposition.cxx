#include "Decomposition/LearnedDecomposition.h"

#include "Core/Error.h"

#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>

#include <cmath>

namespace mtfn {

LearnedModelContract::Output parseLearnedOutput(const std::string& name) {
  if (name == "artifact-free") return LearnedModelContract::Output::ArtifactFree;
  if (name == "residual") return LearnedModelContract::Output::Residual;
  throw InputError("decomposition model output must be \"artifact-free\" or \"residual\", not \"" + name + "\"");
}

struct LearnedDecomposer::Impl {
  cv::dnn::Net net;
  LearnedModelContract contract;
  std::string name;
};

namespace {

std::string shapeText(const cv::Mat& m) {
  std::string s;
  for (int i = 0; i < m.dims; ++i) s += (i ? "x" : "") + std::to_string(m.size[i]);
  return s.empty() ? "(empty)" : s;
}

} // namespace

LearnedDecomposer::LearnedDecomposer(const std::vector<unsigned char>& onnx, const LearnedModelContract& c,
                                     std::string name)
    : impl_(std::make_unique<Impl>()) {
  impl_->name = std::move(name);
  impl_->contract = c;
  if (!(c.inputScale > 0) || !std::isfinite(c.inputScale) || !std::isfinite(c.inputOffset))
    throw InputError(impl_->name + ": the input scale must be finite and > 0, the offset finite");
  if (c.sizeMultiple < 1 || c.sizeMultiple > 1024) throw InputError(impl_->name + ": size multiple must be in 1..1024");
  if (onnx.empty()) throw InputError(impl_->name + ": the model is empty");
  try {
    impl_->net = cv::dnn::readNetFromONNX(reinterpret_cast<const char*>(onnx.data()), onnx.size());
  } catch (const cv::Exception& e) {
    throw InputError(impl_->name + ": not an ONNX model OpenCV can import: " + e.err);
  }
  if (impl_->net.empty()) throw InputError(impl_->name + ": the ONNX model has no layers");
  impl_->net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  impl_->net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
}

LearnedDecomposer::~LearnedDecomposer() = default;
LearnedDecomposer::LearnedDecomposer(LearnedDecomposer&&) noexcept = default;
LearnedDecomposer& LearnedDecomposer::operator=(LearnedDecomposer&&) noexcept = default;

const LearnedModelContract& LearnedDecomposer::contract() const { return impl_->contract; }

FluoroDecomposition LearnedDecomposer::decompose(const cv::Mat& L) {
  const std::string& name = impl_->name;
  const LearnedModelContract& c = impl_->contract;
  if (L.empty() || L.type() != CV_32FC1) throw InputError("decomposition: the image must be CV_32F, one channel");
  if (!cv::checkRange(L)) throw InputError("decomposition: the image has non-finite values");
  // Pad to the size multiple, normalise, NCHW.
  const int m = c.sizeMultiple;
  const int H = (L.rows + m - 1) / m * m, W = (L.cols + m - 1) / m * m;
  cv::Mat padded;
  cv::copyMakeBorder(L, padded, 0, H - L.rows, 0, W - L.cols, cv::BORDER_REFLECT_101);
  cv::Mat x;
  padded.convertTo(x, CV_32F, 1.0 / c.inputScale, -c.inputOffset / c.inputScale);
  const int shape[] = {1, 1, H, W};
  cv::Mat blob(4, shape, CV_32F);
  x.copyTo(cv::Mat(H, W, CV_32F, blob.ptr<float>()));
  cv::Mat y;
  try {
    impl_->net.setInput(blob);
    y = impl_->net.forward();
  } catch (const cv::Exception& e) {
    throw InputError(name + ": the model does not accept a 1x1x" + std::to_string(H) + "x" + std::to_string(W) +
                     " float32 input (OpenCV: " + e.err + ")");
  }
  if (y.dims != 4 || y.size[0] != 1 || y.size[1] != 1 || y.size[2] != H || y.size[3] != W || y.type() != CV_32F)
    throw InputError(name + ": the model's output is " + shapeText(y) + ", expected 1x1x" + std::to_string(H) + "x" +
                     std::to_string(W) + " float32");
  cv::Mat out = cv::Mat(H, W, CV_32F, y.ptr<float>())(cv::Rect(0, 0, L.cols, L.rows)).clone();
  if (!cv::checkRange(out)) throw InputError(name + ": the model's output has non-finite values");
  FluoroDecomposition d;
  if (c.output == LearnedModelContract::Output::ArtifactFree) {
    out.convertTo(d.artifactFree, CV_32F, c.inputScale, c.inputOffset);
    d.residual = L - d.artifactFree;
  } else {
    cv::Mat r;
    out.convertTo(r, CV_32F, c.inputScale, 0.0);
    d.artifactFree = L - r;
    d.residual = L - d.artifactFree; // so that the two add up to the input exactly
  }
  d.fiducialImage = cv::Mat::zeros(L.size(), CV_32F);
  d.coilImage = cv::Mat::zeros(L.size(), CV_32F);
  d.inpainted = cv::Mat::zeros(L.size(), CV_8U);
  d.flags.push_back("learned_model");
  return d;
}

} // namespace mtfn
