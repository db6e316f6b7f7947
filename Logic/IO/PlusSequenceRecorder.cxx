#include "IO/PlusSequenceRecorder.h"

#include "Core/Error.h"
#include "IO/AtomicFile.h"
#include "IO/PlusSequenceHeader.h"

#include <zlib.h>

#include <algorithm>
#include <filesystem>
#include <vector>

namespace mtfn {

/// One zlib stream over all frames, written to the pixel file as it is produced.
struct PlusSequenceRecorder::Deflater {
  z_stream z{};
  std::vector<uint8_t> out = std::vector<uint8_t>(1 << 18);
  Deflater() {
    // Level 1, as writePlusSequenceWithImages: fluoroscopy barely compresses further, and
    // the recorder must keep up with 30 fps on the receive path.
    if (deflateInit(&z, 1) != Z_OK) throw ProcessingError("zlib: deflateInit failed");
  }
  ~Deflater() { deflateEnd(&z); }
  /// Returns the compressed bytes written.
  uint64_t push(std::ofstream& to, const uint8_t* data, size_t bytes, bool finish) {
    uint64_t written = 0;
    z.next_in = const_cast<uint8_t*>(data);
    z.avail_in = static_cast<uInt>(bytes);
    const int flush = finish ? Z_FINISH : Z_NO_FLUSH;
    int rc = Z_OK;
    do {
      z.next_out = out.data();
      z.avail_out = static_cast<uInt>(out.size());
      rc = deflate(&z, flush);
      const size_t n = out.size() - z.avail_out;
      to.write(reinterpret_cast<const char*>(out.data()), std::streamsize(n));
      written += n;
    } while (z.avail_out == 0 || (finish && rc != Z_STREAM_END));
    return written;
  }
};

PlusSequenceRecorder::PlusSequenceRecorder(std::string path, int reorderFrames)
    : path_(std::move(path)),
      fieldsPath_(path_ + ".fields.partial"),
      pixelsPath_(path_ + ".pixels.partial"),
      reorderFrames_(std::max(1, reorderFrames)),
      zip_(std::make_unique<Deflater>()) {
  fields_.open(fieldsPath_, std::ios::binary | std::ios::trunc);
  if (!fields_) throw InputError("cannot record to " + path_ + ": cannot create " + fieldsPath_);
  pixels_.open(pixelsPath_, std::ios::binary | std::ios::trunc);
  if (!pixels_) throw InputError("cannot record to " + path_ + ": cannot create " + pixelsPath_);
  fields_.precision(17);
}

PlusSequenceRecorder::~PlusSequenceRecorder() {
  if (finished_) return;
  // What arrived stays on disk: the held frames are written and the files flushed.
  try {
    while (!pending_.empty()) writeOldest();
  } catch (...) {}
  fields_.flush();
  pixels_.flush();
}

void PlusSequenceRecorder::addTransform(double t, const std::string& name, const Mat4& m, const std::string& status) {
  if (finished_) return;
  if (t <= lastWritten_) {
    // Older than a frame already on disk: a frame of its own (out of order), kept.
    ++stats_.late;
    Frame f;
    f.transforms[name] = {m, status.empty() ? "OK" : status};
    ++stats_.transforms;
    writeFrame(t, f);
    return;
  }
  Frame& f = pending_[t];
  if (f.transforms.count(name)) ++stats_.duplicates;
  else ++stats_.transforms;
  f.transforms[name] = {m, status.empty() ? "OK" : status};
  while (int(pending_.size()) > reorderFrames_) writeOldest();
}

void PlusSequenceRecorder::addImage(double t, const cv::Mat& pixels, const Vec3& spacing) {
  if (finished_ || pixels.empty()) return;
  if (!metaElementType(pixels.depth()) || pixels.channels() > 4) {
    ++stats_.leftOut;
    return;
  }
  if (type_ < 0) {
    width_ = pixels.cols, height_ = pixels.rows, type_ = pixels.type();
    spacing_ = spacing;
  } else if (pixels.cols != width_ || pixels.rows != height_ || pixels.type() != type_) {
    ++stats_.leftOut;
    return;
  }
  if (t <= lastWritten_) {
    ++stats_.late;
    Frame f;
    f.image = pixels;
    ++stats_.images;
    writeFrame(t, f);
    return;
  }
  Frame& f = pending_[t];
  if (!f.image.empty()) ++stats_.duplicates;
  else ++stats_.images;
  f.image = pixels; // shared, not copied: the sender's buffer is immutable once stored
  while (int(pending_.size()) > reorderFrames_) writeOldest();
}

void PlusSequenceRecorder::writeOldest() {
  auto it = pending_.begin();
  const double t = it->first;
  const Frame f = std::move(it->second);
  pending_.erase(it);
  writeFrame(t, f);
  lastWritten_ = std::max(lastWritten_, t);
}

void PlusSequenceRecorder::writePixels(const uint8_t* data, size_t bytes) {
  compressedBytes_ += zip_->push(pixels_, data, bytes, false);
}

void PlusSequenceRecorder::writeZeroFrames(uint64_t count) {
  zeros_.resize(size_t(width_) * height_ * CV_ELEM_SIZE(type_), 0);
  for (uint64_t i = 0; i < count; ++i) writePixels(zeros_.data(), zeros_.size());
}

void PlusSequenceRecorder::writeFrame(double t, const Frame& f) {
  const bool haveImage = !f.image.empty();
  if (type_ >= 0 && framesBeforeFirstImage_ > 0) {
    // The frames before the first image get zero pixels now that the size is known.
    writeZeroFrames(framesBeforeFirstImage_);
    framesBeforeFirstImage_ = 0;
  }
  if (haveImage) {
    const cv::Mat c = f.image.isContinuous() ? f.image : f.image.clone();
    writePixels(c.data, c.total() * c.elemSize());
  } else if (type_ >= 0) {
    writeZeroFrames(1);
  } else {
    ++framesBeforeFirstImage_;
  }
  writePlusFrameFields(fields_, (long long)stats_.frames, f.transforms, t, haveImage);
  ++stats_.frames;
  if (!fields_ || !pixels_)
    throw InputError("cannot record to " + path_ + ": write failed (disk full?); what was written is in " +
                     fieldsPath_ + " and " + pixelsPath_);
}

PlusRecordingStats PlusSequenceRecorder::finish() {
  if (finished_) return stats_;
  while (!pending_.empty()) writeOldest();
  const bool images = type_ >= 0;
  if (images) compressedBytes_ += zip_->push(pixels_, nullptr, 0, true);
  fields_.close();
  pixels_.close();
  if (!fields_ || !pixels_)
    throw InputError("cannot record to " + path_ + ": write failed (disk full?); what was written is in " +
                     fieldsPath_ + " and " + pixelsPath_);
  writeAtomically(path_, [&](const std::string& tmp) {
    std::ofstream o(tmp, std::ios::binary);
    writePlusHeaderTop(o, images ? width_ : 0, images ? height_ : 0, (long long)stats_.frames, images ? type_ : CV_8UC1,
                       images ? spacing_ : Vec3(1, 1, 1), images, compressedBytes_);
    // (operator<< of an empty streambuf would set failbit: an empty file is not copied.)
    if (std::filesystem::file_size(fieldsPath_) > 0) o << std::ifstream(fieldsPath_, std::ios::binary).rdbuf();
    o << "ElementDataFile = LOCAL\n";
    if (images && std::filesystem::file_size(pixelsPath_) > 0)
      o << std::ifstream(pixelsPath_, std::ios::binary).rdbuf();
    o.close();
    if (!o)
      throw InputError("cannot write " + path_ + ": write failed (disk full?); the recording is kept in " +
                       fieldsPath_ + " and " + pixelsPath_);
  });
  std::error_code ec;
  std::filesystem::remove(fieldsPath_, ec);
  std::filesystem::remove(pixelsPath_, ec);
  finished_ = true;
  return stats_;
}

} // namespace mtfn
