// What the fuzz targets' seeds showed in the OpenIGTLink codec (Docs/Reliability.md): a TDATA
// element is 70 packed bytes, so its floats sit at addresses that are not 4-byte aligned;
// reading or writing them through a float pointer was undefined behaviour (UBSan: misaligned
// load/store; x86 tolerates it, other CPUs and optimisers need not). The oracle: elements
// encoded, then decoded from every byte offset of a buffer, give back the matrices
// (float precision); under the sanitizer build the old code aborted here.
#include "OpenIGTLink/MessageContent.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

using namespace mtfn;
using namespace mtfn::igtlink;

TEST(IGTLFuzzFindings, TrackingDataRoundTripsAtEveryAlignment) {
  std::vector<TrackingElement> in(3);
  for (int i = 0; i < 3; ++i) {
    in[i].name = "Tool" + std::to_string(i);
    in[i].matrix.topLeftCorner<3, 3>() =
        Eigen::AngleAxisd(0.3 * (i + 1), Vec3(1, 2, 3).normalized()).toRotationMatrix();
    in[i].matrix.topRightCorner<3, 1>() = Vec3(10.5 * i, -20, 300);
  }
  const std::vector<uint8_t> bytes = encodeTrackingData(in);
  ASSERT_EQ(bytes.size(), 3u * 70u);
  for (size_t offset = 0; offset < 4; ++offset) {
    std::vector<uint8_t> buffer(offset + bytes.size());
    std::copy(bytes.begin(), bytes.end(), buffer.begin() + static_cast<long>(offset));
    const std::vector<TrackingElement> out = decodeTrackingData(buffer.data() + offset, bytes.size());
    ASSERT_EQ(out.size(), in.size());
    for (size_t i = 0; i < in.size(); ++i) {
      EXPECT_EQ(out[i].name, in[i].name);
      EXPECT_LT((out[i].matrix - in[i].matrix).cwiseAbs().maxCoeff(), 1e-4) << "offset " << offset << " element " << i;
    }
  }
}
