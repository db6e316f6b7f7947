// The learned decomposition's loader and contract (OpenCV DNN, ONNX) with small models
// written here by Debian's python3-onnx with known weights, so the output is a closed
// form; and the bad models a user may bring, each refused with the reason.
#include "Core/Error.h"
#include "Decomposition/LearnedDecomposition.h"
#include "IO/ModelFile.h"
#include "TestSupport.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

using namespace mtfn;

namespace {

/// Writes the models with /usr/bin/python3 (onnx): conv (cin -> cout channels, 3x3, the
/// centre tap 1: the identity per channel), an optional Relu, then + k. Returns false when
/// python3-onnx is missing.
bool writeModel(const std::string& path, int cin, int cout, bool relu, double k, int opset = 11) {
  const std::string script = path + ".py";
  std::ofstream py(script);
  py << "import numpy as np, onnx\n"
        "from onnx import helper, numpy_helper, TensorProto\n"
     << "cin, cout, relu, k, opset = " << cin << ", " << cout << ", " << (relu ? "True" : "False") << ", " << k << ", "
     << opset << "\n"
     << "W = np.zeros((cout, cin, 3, 3), np.float32); W[:, :, 1, 1] = 1\n"
        "nodes = [helper.make_node('Conv', ['x', 'W', 'B'], ['c'], kernel_shape=[3, 3], pads=[1, 1, 1, 1])]\n"
        "last = 'c'\n"
        "if relu:\n"
        "    nodes.append(helper.make_node('Relu', ['c'], ['r'])); last = 'r'\n"
        "nodes.append(helper.make_node('Add', [last, 'k'], ['y']))\n"
        "init = [numpy_helper.from_array(W, 'W'), numpy_helper.from_array(np.zeros(cout, np.float32), 'B'),\n"
        "        numpy_helper.from_array(np.full((1, 1, 1, 1), k, np.float32), 'k')]\n"
        "g = helper.make_graph(nodes, 'test', [helper.make_tensor_value_info('x', TensorProto.FLOAT, [1, cin, 'H', 'W'])],\n"
        "                      [helper.make_tensor_value_info('y', TensorProto.FLOAT, [1, cout, 'H', 'W'])], init)\n"
        "m = helper.make_model(g, opset_imports=[helper.make_opsetid('', opset)])\n"
        "m.ir_version = 6\n"
        "onnx.checker.check_model(m)\n"
     << "onnx.save(m, '" << path << "')\n";
  py.close();
  return std::system(("/usr/bin/python3 " + script + " > " + path + ".log 2>&1").c_str()) == 0;
}

cv::Mat testImage(int w, int h) {
  cv::Mat L(h, w, CV_32F);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) L.at<float>(y, x) = float(std::sin(0.3 * x) * std::cos(0.2 * y) + 0.01 * x);
  return L;
}

#define MTFN_REQUIRE_MODEL(ok) \
  if (!(ok)) GTEST_SKIP() << "python3-onnx (/usr/bin/python3 -c 'import onnx') is not available"

} // namespace

// Identity conv, Relu, + k, under the contract's normalisation and padding: the output is
// (max((L - offset) / scale, 0) + k) scale + offset, cropped back from the padded size.
TEST(DecompositionLearned, ModelOutputIsTheClosedForm) {
  test::TempDir dir;
  const std::string path = dir.file("relu_add.onnx");
  MTFN_REQUIRE_MODEL(writeModel(path, 1, 1, true, 0.25));
  LearnedModelContract c;
  c.inputOffset = 0.5;
  c.inputScale = 2.0;
  c.sizeMultiple = 8;
  LearnedDecomposer model = readDecompositionModel(path, c);
  const cv::Mat L = testImage(61, 45); // not multiples of 8: padded and cropped
  const FluoroDecomposition d = model.decompose(L);
  ASSERT_EQ(d.artifactFree.size(), L.size());
  double worst = 0;
  for (int y = 0; y < L.rows; ++y)
    for (int x = 0; x < L.cols; ++x) {
      const double l = L.at<float>(y, x), expect = (std::max((l - 0.5) / 2.0, 0.0) + 0.25) * 2.0 + 0.5;
      worst = std::max(worst, std::abs(d.artifactFree.at<float>(y, x) - expect));
    }
  EXPECT_LT(worst, 1e-5);
  EXPECT_LT(cv::norm(d.artifactFree + d.residual - L, cv::NORM_INF), 1e-6); // float rounding
  EXPECT_EQ(d.flags, std::vector<std::string>{"learned_model"});

  // The same network read as a residual model: residual = (max(x, 0) + k) scale.
  c.output = LearnedModelContract::Output::Residual;
  LearnedDecomposer residualModel = readDecompositionModel(path, c);
  const FluoroDecomposition r = residualModel.decompose(L);
  const double l = L.at<float>(10, 20);
  EXPECT_NEAR(r.residual.at<float>(10, 20), (std::max((l - 0.5) / 2.0, 0.0) + 0.25) * 2.0, 1e-5);
  EXPECT_NEAR(r.artifactFree.at<float>(10, 20) + r.residual.at<float>(10, 20), l, 1e-6);
}

TEST(DecompositionLearned, BadModelsAreRefusedWithTheReason) {
  test::TempDir dir;
  // Missing file, and bytes that are no model.
  try {
    readDecompositionModel(dir.file("absent.onnx"));
    ADD_FAILURE() << "a missing model was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("absent.onnx: decomposition model not found"), std::string::npos) << e.what();
  }
  {
    std::ofstream(dir.file("junk.onnx")) << "this is not a protobuf";
    try {
      readDecompositionModel(dir.file("junk.onnx"));
      ADD_FAILURE() << "junk was accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("not an ONNX model"), std::string::npos) << e.what();
    }
  }
  // A model for three-channel input: refused when run on the one-channel image.
  const std::string three = dir.file("three.onnx"), two = dir.file("two.onnx");
  MTFN_REQUIRE_MODEL(writeModel(three, 3, 1, false, 0.0) && writeModel(two, 1, 2, false, 0.0));
  const cv::Mat L = testImage(32, 32);
  {
    LearnedDecomposer m = readDecompositionModel(three);
    try {
      m.decompose(L);
      ADD_FAILURE() << "a 3-channel model ran";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("does not accept a 1x1x32x32 float32 input"), std::string::npos) << e.what();
    }
  }
  // A model whose output has two channels.
  {
    LearnedDecomposer m = readDecompositionModel(two);
    try {
      m.decompose(L);
      ADD_FAILURE() << "a 2-channel output was accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("output is 1x2x32x32, expected 1x1x32x32"), std::string::npos) << e.what();
    }
  }
  // A bad contract and a bad image.
  EXPECT_THROW(readDecompositionModel(two, LearnedModelContract{LearnedModelContract::Output::ArtifactFree, 0, 0, 1}),
               InputError);
  LearnedDecomposer ok = readDecompositionModel(two);
  EXPECT_THROW(ok.decompose(cv::Mat(8, 8, CV_8U, cv::Scalar(0))), InputError);
  EXPECT_THROW(parseLearnedOutput("both"), InputError);
}
