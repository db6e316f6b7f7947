#include "IO/PlusSequenceHeader.h"

#include <opencv2/core.hpp>

#include <cstdio>

namespace mtfn {

const char* metaElementType(int depth) {
  switch (depth) {
    case CV_8U: return "MET_UCHAR";
    case CV_8S: return "MET_CHAR";
    case CV_16U: return "MET_USHORT";
    case CV_16S: return "MET_SHORT";
    case CV_32S: return "MET_INT";
    case CV_32F: return "MET_FLOAT";
    case CV_64F: return "MET_DOUBLE";
    default: return nullptr;
  }
}

void writePlusHeaderTop(std::ostream& s, int width, int height, long long frames, int type, const Vec3& spacing,
                        bool compressed, unsigned long long compressedBytes) {
  const char* met = metaElementType(CV_MAT_DEPTH(type));
  s.precision(17);
  s << "ObjectType = Image\nNDims = 3\nAnatomicalOrientation = RAI\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
    << "CompressedData = " << (compressed ? "True" : "False") << "\n";
  if (compressed) s << "CompressedDataSize = " << compressedBytes << "\n";
  s << "TransformMatrix = 1 0 0 0 1 0 0 0 1\nOffset = 0 0 0\nCenterOfRotation = 0 0 0\n"
    << "ElementSpacing = " << spacing[0] << " " << spacing[1] << " " << spacing[2] << "\n"
    << "DimSize = " << width << " " << height << " " << frames << "\n"
    << "ElementNumberOfChannels = " << CV_MAT_CN(type) << "\nElementType = " << (met ? met : "MET_UCHAR") << "\n"
    << "Kinds = domain domain list\nUltrasoundImageOrientation = MF\n";
}

void writePlusFrameFields(std::ostream& s, long long frame,
                          const std::map<std::string, std::pair<Mat4, std::string>>& transforms, double timestamp,
                          bool imageValid) {
  char label[32];
  std::snprintf(label, sizeof label, "Seq_Frame%04lld_", frame);
  for (const auto& [name, t] : transforms) {
    s << label << name << "Transform =";
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) s << ' ' << t.first(r, c);
    s << '\n' << label << name << "TransformStatus = " << t.second << '\n';
  }
  s << label << "Timestamp = " << timestamp << '\n'
    << label << "ImageStatus = " << (imageValid ? "OK" : "INVALID") << '\n';
}

} // namespace mtfn
