#pragma once
// The image frames of a Plus sequence metafile (.igs.mha, .seq.mha; Docs/OpenIGTLink.md): the
// pixel data after "ElementDataFile = LOCAL", raw or zlib-compressed (CompressedData =
// True, one zlib stream over all frames, as Plus and MetaIO write it). Frames are read one
// after another, so a recording of thousands of 1024^2 frames never sits in memory.
// PlusSequence.h reads the tracker fields of the same header.
#include "Geometry/RigidTransform.h"
#include "IO/PlusSequence.h"

#include <opencv2/core.hpp>

#include <cstdint>
#include <fstream>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace mtfn {

struct PlusImageLayout {
  std::string path;
  int width = 0, height = 0, frames = 0; ///< DimSize = W H N (W = H = 0: tracker-only)
  int channels = 1;                      ///< ElementNumberOfChannels (3: RGB)
  int depth = CV_8U;                     ///< OpenCV depth of ElementType
  bool compressed = false;               ///< CompressedData
  bool bigEndian = false;                ///< BinaryDataByteOrderMSB
  uint64_t dataOffset = 0;               ///< byte offset of the pixel data in the file
  Vec3 spacing{1, 1, 1};                 ///< ElementSpacing, mm
  std::string orientation;               ///< UltrasoundImageOrientation ("MF", ...), "" if absent
  std::vector<bool> frameValid;          ///< per frame: Seq_FrameNNNN_ImageStatus is not INVALID
  bool hasImages() const { return width > 0 && height > 0 && frames > 0; }
  size_t frameBytes() const;
};

/// Parse the header's image fields. InputError naming the file and field for: no
/// ElementDataFile line, ElementDataFile other than LOCAL, a DimSize that is not 3 or
/// 4 (depth 1) non-negative integers, an ElementType without a pixel type while the frames
/// have pixels, a channel count outside 1..4, uncompressed data shorter than the frames.
PlusImageLayout readPlusImageLayout(const std::string& path);

/// Frames in file order.
class PlusImageReader {
public:
  explicit PlusImageReader(const std::string& path);
  ~PlusImageReader();
  PlusImageReader(const PlusImageReader&) = delete;
  PlusImageReader& operator=(const PlusImageReader&) = delete;

  const PlusImageLayout& layout() const { return layout_; }
  /// The next frame (height x width, `channels` interleaved, host byte order) into
  /// `frame`; false after the last one. InputError naming the file when the data ends early
  /// or does not inflate.
  bool next(cv::Mat& frame);
  int nextIndex() const { return next_; }
  /// Back to frame 0 (for looping).
  void rewind();

private:
  PlusImageLayout layout_;
  std::ifstream in_;
  struct Inflater;
  std::unique_ptr<Inflater> zip_;
  int next_ = 0;
};

/// Write a Plus sequence with images, as Plus records one: the tracker fields of `sequence`
/// (as writePlusSequence writes them) and one frame per sequence frame from frameAt(f), all
/// `width` x `height` of OpenCV type `type` (CV_8UC1, CV_8UC3, CV_16UC1, ...); an empty Mat
/// writes zeros with ImageStatus INVALID. zlib-compressed (CompressedData = True) when
/// `compress`. Atomic. InputError for a frame of another size or type.
void writePlusSequenceWithImages(const PlusSequence& sequence, int width, int height, int type, const Vec3& spacing,
                                 const std::function<cv::Mat(int frame)>& frameAt, const std::string& path,
                                 bool compress = true);

} // namespace mtfn
