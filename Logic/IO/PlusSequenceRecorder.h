#pragma once
// Recording a live stream as a Plus sequence file (.igs.mha; Docs/Formats.md) while it
// arrives, with memory that does not grow with the recording's length: a navigation session
// records for an hour at 30 fps, which no buffer in memory holds (1 MB a frame).
//
// Frames are the distinct sender timestamps (Plus sends a tracked frame's transforms and image
// with one timestamp). Messages are held in a short reordering window (a few frames, since
// transforms and images of one instant may arrive interleaved), then each frame's fields go to
// a text file and its pixels (zlib, CompressedData = True, as Plus writes) to a data file, both
// beside the destination. finish() writes the sequence as writePlusSequenceWithImages would
// (header, then the data) to a temporary sibling and renames it onto the destination. If the
// process dies first, the two partial files stay on disk (nothing recorded is deleted).
#include "Geometry/RigidTransform.h"

#include <opencv2/core.hpp>

#include <cstdint>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace mtfn {

struct PlusRecordingStats {
  uint64_t frames = 0;     ///< frames written (distinct sender timestamps)
  uint64_t transforms = 0; ///< transform messages kept
  uint64_t images = 0;     ///< image messages kept
  uint64_t late = 0;       ///< messages older than a frame already written: written as a frame of their own
  uint64_t leftOut = 0;    ///< images of another size or type than the first (a sequence has one)
  uint64_t duplicates = 0; ///< a second message of a device at the same timestamp: the newer kept
};

class PlusSequenceRecorder {
public:
  /// Starts the partial files next to `path` (`path`.fields.partial, `path`.pixels.partial).
  /// InputError naming the file when they cannot be created. `reorderFrames`: frames held
  /// before being written, oldest first.
  explicit PlusSequenceRecorder(std::string path, int reorderFrames = 8);
  /// Without finish(): the partial files are kept (flushed), nothing is renamed.
  ~PlusSequenceRecorder();
  PlusSequenceRecorder(const PlusSequenceRecorder&) = delete;
  PlusSequenceRecorder& operator=(const PlusSequenceRecorder&) = delete;

  /// T_Device^Frame of "<Device>To<Frame>" (name without the "Transform" suffix), mm, with
  /// Plus's status ("OK", "MISSING", ...; "" is written as OK), at the sender's time (s).
  void addTransform(double senderTime, const std::string& name, const Mat4& matrix, const std::string& status);
  /// An image frame (any OpenCV type of 1-4 channels that MetaIO names), spacing in mm.
  void addImage(double senderTime, const cv::Mat& pixels, const Vec3& spacing);

  /// Writes the held frames and the destination file (atomically), removes the partial
  /// files and returns the counts. InputError naming the file when a write fails (disk full:
  /// the partial files are then kept). Calls after finish() are ignored.
  PlusRecordingStats finish();
  const PlusRecordingStats& stats() const { return stats_; }
  const std::string& path() const { return path_; }

private:
  struct Frame {
    std::map<std::string, std::pair<Mat4, std::string>> transforms; ///< name -> matrix, status
    cv::Mat image;
  };
  void writeOldest();
  void writeFrame(double time, const Frame& frame);
  void writePixels(const uint8_t* data, size_t bytes);
  void writeZeroFrames(uint64_t count);

  std::string path_, fieldsPath_, pixelsPath_;
  int reorderFrames_;
  std::map<double, Frame> pending_;
  double lastWritten_ = -1e300;
  std::ofstream fields_, pixels_;
  struct Deflater;
  std::unique_ptr<Deflater> zip_;
  int width_ = 0, height_ = 0, type_ = -1;
  Vec3 spacing_{1, 1, 1};
  uint64_t framesBeforeFirstImage_ = 0; ///< image-less frames written before the size was known
  uint64_t compressedBytes_ = 0;
  std::vector<uint8_t> zeros_; ///< one frame of zero pixels
  bool finished_ = false;
  PlusRecordingStats stats_;
};

} // namespace mtfn
