// ImageIO.h: PNG/TIFF through OpenCV, MetaImage through the ITK bridge (ITKBridge.h).
// Values are never scaled: an 8-bit 200 reads as 200.0f, and a float written to a
// 16-bit file is rounded to the nearest integer or refused when out of range.
#include "IO/ImageIO.h"

#include "Core/Error.h"
#include "IO/AtomicFile.h"
#include "IO/DetachedWrite.h"
#include "IO/FileName.h"
#include "IO/ITKBridge.h"

#include <opencv2/imgcodecs.hpp>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

namespace mtfn {
namespace {

namespace fs = std::filesystem;

enum class ImageFormat { Png, Tiff, MetaImage, MetaImageDetached };

const char* const kSupported = "supported: .png, .tif, .tiff, .mha, .mhd";

bool imageFormat(const std::string& path, ImageFormat& format) {
  if (hasExtension(path, ".png")) format = ImageFormat::Png;
  else if (hasExtension(path, ".tif") || hasExtension(path, ".tiff")) format = ImageFormat::Tiff;
  else if (hasExtension(path, ".mha")) format = ImageFormat::MetaImage;
  else if (hasExtension(path, ".mhd")) format = ImageFormat::MetaImageDetached;
  else return false;
  return true;
}

/// The single grey channel of an OpenCV image. Colour is accepted only when every
/// colour channel is equal (a grey picture saved as RGB), alpha only when fully opaque.
cv::Mat greyChannel(const cv::Mat& m) {
  const int n = m.channels();
  if (n == 1) return m;
  if (n > 4) throw InputError("it has " + std::to_string(n) + " channels; a single-channel image is needed");
  std::vector<cv::Mat> ch;
  cv::split(m, ch);
  const int colours = (n == 2) ? 1 : 3;
  const bool hasAlpha = (n == 2 || n == 4);
  for (int c = 1; c < colours; ++c) {
    if (cv::countNonZero(ch[c] != ch[0]) != 0)
      throw InputError("it is a colour image whose channels differ; a single-channel (grey) image is needed");
  }
  if (hasAlpha) {
    const double opaque = m.depth() == CV_8U ? 255.0 : m.depth() == CV_16U ? 65535.0 : 1.0;
    double lo = 0, hi = 0;
    cv::minMaxLoc(ch[n - 1], &lo, &hi);
    if (lo != opaque) throw InputError("it has a transparency channel that is not fully opaque");
  }
  return ch[0];
}

cv::Mat readWithOpenCV(const std::string& path, ImageFormat format) {
  try {
    if (format == ImageFormat::Tiff) {
      const size_t pages = cv::imcount(path, cv::IMREAD_UNCHANGED);
      if (pages > 1)
        throw InputError("it holds " + std::to_string(pages) + " pages (a 3D stack); a 2D image is needed");
    }
    const cv::Mat m = cv::imread(path, cv::IMREAD_UNCHANGED);
    if (m.empty()) throw InputError("it cannot be decoded (corrupt or not a PNG/TIFF file)");
    if (m.dims != 2) throw InputError("it is not a 2D image");
    cv::Mat grey = greyChannel(m), out;
    grey.convertTo(out, CV_32F);
    return out;
  } catch (const cv::Exception& e) { throw InputError(std::string("it cannot be decoded (") + e.what() + ")"); }
}

cv::Mat readWithITK(const std::string& path) {
  itkbridge::RawImage raw = itkbridge::readImageFile(path, itkbridge::FileFormat::MetaImage);
  if (raw.size[2] != 1) {
    std::ostringstream s;
    s << "it is a 3D image (" << raw.size[0] << "x" << raw.size[1] << "x" << raw.size[2] << "); a 2D image is needed";
    throw InputError(s.str());
  }
  cv::Mat out(raw.size[1], raw.size[0], CV_32F);
  std::memcpy(out.ptr<float>(), raw.values.data(), raw.values.size() * sizeof(float));
  return out;
}

/// Round to integers and check the range of the requested depth; throws naming the
/// first pixel (u = column, v = row) outside it.
cv::Mat toInteger(const cv::Mat& image, ImageDepth depth) {
  const double maxValue = depth == ImageDepth::UInt8 ? 255.0 : 65535.0;
  cv::Mat out(image.size(), CV_32F);
  for (int v = 0; v < image.rows; ++v) {
    const float* in = image.ptr<float>(v);
    float* o = out.ptr<float>(v);
    for (int u = 0; u < image.cols; ++u) {
      const double r = std::nearbyint(static_cast<double>(in[u]));
      if (!(r >= 0.0 && r <= maxValue)) {
        std::ostringstream s;
        s << "pixel (u " << u << ", v " << v << ") = " << in[u] << " is outside [0, " << maxValue << "] of "
          << (depth == ImageDepth::UInt8 ? "8" : "16") << "-bit storage";
        throw InputError(s.str());
      }
      o[u] = static_cast<float>(r);
    }
  }
  return out;
}

itkbridge::DiskScalar diskScalar(ImageDepth depth) {
  switch (depth) {
    case ImageDepth::UInt8: return itkbridge::DiskScalar::UInt8;
    case ImageDepth::UInt16: return itkbridge::DiskScalar::UInt16;
    case ImageDepth::Float32: break;
  }
  return itkbridge::DiskScalar::Float32;
}

void writeWithOpenCV(const cv::Mat& values, const std::string& file, ImageFormat format, ImageDepth depth) {
  cv::Mat stored;
  if (depth == ImageDepth::Float32) {
    stored = values; // TIFF only; PNG is refused before
  } else {
    values.convertTo(stored, depth == ImageDepth::UInt8 ? CV_8U : CV_16U);
  }
  std::vector<int> params;
  if (format == ImageFormat::Tiff) params = {cv::IMWRITE_TIFF_COMPRESSION, 1}; // none: any reader copes
  try {
    if (!cv::imwrite(file, stored, params)) throw InputError("the encoder failed (folder not writable, or disk full?)");
  } catch (const cv::Exception& e) { throw InputError(std::string("the encoder failed (") + e.what() + ")"); }
}

void writeWithITK(const cv::Mat& values, const std::string& file, ImageDepth depth) {
  itkbridge::RawImage raw;
  raw.dimensions = 2;
  raw.size = {values.cols, values.rows, 1};
  raw.values.resize(values.total());
  for (int v = 0; v < values.rows; ++v)
    std::memcpy(raw.values.data() + static_cast<size_t>(v) * values.cols, values.ptr<float>(v),
                values.cols * sizeof(float));
  itkbridge::writeImageFile(raw, file, itkbridge::FileFormat::MetaImage, diskScalar(depth), false);
}

/// Whether two CV_32F images hold the same values, NaN equal to NaN and -0 to +0 (an
/// integer file stores no sign of zero), row by row (either may be a region of a larger matrix).
bool sameFloats(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  for (int v = 0; v < a.rows; ++v) {
    const float *x = a.ptr<float>(v), *y = b.ptr<float>(v);
    for (int u = 0; u < a.cols; ++u)
      if (!(x[u] == y[u] || (std::isnan(x[u]) && std::isnan(y[u])))) return false;
  }
  return true;
}

} // namespace

cv::Mat readImage(const std::string& path) {
  const std::string what = "cannot read image " + path + ": ";
  try {
    std::error_code ec;
    const fs::file_status status = fs::status(path, ec);
    if (!fs::exists(status)) throw InputError("no such file");
    if (fs::is_directory(status)) throw InputError("it is a folder, not an image file");
    ImageFormat format;
    if (!imageFormat(path, format)) throw InputError(std::string("unknown file extension (") + kSupported + ")");
    if (!std::ifstream(path, std::ios::binary))
      throw InputError(std::string("it cannot be opened (") + std::strerror(errno) + ")");
    if (format == ImageFormat::Png || format == ImageFormat::Tiff) return readWithOpenCV(path, format);
    return readWithITK(path);
  } catch (const InputError& e) { throw InputError(what + e.what()); }
}

void writeImage(const cv::Mat& image, const std::string& path, ImageDepth depth) {
  const std::string what = "cannot write image " + path + ": ";
  ImageFormat format;
  if (!imageFormat(path, format)) throw InputError(what + "unknown file extension (" + kSupported + ")");
  if (image.empty() || image.type() != CV_32FC1 || image.dims != 2)
    throw InputError(what + "the image must be a non-empty single-channel CV_32F matrix");
  if (format == ImageFormat::Png && depth == ImageDepth::Float32)
    throw InputError(what + "PNG stores 8- or 16-bit integers; ask for UInt8 or UInt16 (or write .tif/.mha)");
  const fs::path parent = fs::path(path).parent_path();
  std::error_code ec;
  if (!parent.empty() && !fs::is_directory(parent, ec)) throw InputError(what + "its folder does not exist");

  cv::Mat values;
  try {
    values = depth == ImageDepth::Float32 ? image : toInteger(image, depth);
  } catch (const InputError& e) { throw InputError(what + e.what()); }
  const auto write = [&](const std::string& file) {
    try {
      if (format == ImageFormat::Png || format == ImageFormat::Tiff) {
        writeWithOpenCV(values, file, format, depth);
      } else {
        writeWithITK(values, file, depth);
      }
    } catch (const InputError& e) { throw InputError(what + e.what()); }
    // libpng, libtiff and MetaIO may meet a full disk without reporting it: read the file
    // back before it is renamed into place as if complete.
    cv::Mat back;
    try {
      back = readImage(file);
    } catch (const InputError& e) {
      throw InputError(what + "the written file does not read back (disk full?): " + e.what());
    }
    if (!sameFloats(back, values))
      throw InputError(what + "the written file reads back with other values (disk full?)");
  };
  if (format == ImageFormat::MetaImageDetached) {
    writeDetachedAtomically(path, write);
  } else {
    writeAtomically(path, write);
  }
}

} // namespace mtfn

namespace mtfn {

void writeColorImage(const cv::Mat& bgr, const std::string& path) {
  const std::string what = "cannot write image " + path + ": ";
  ImageFormat format;
  if (!imageFormat(path, format) || format != ImageFormat::Png)
    throw InputError(what + "colour overlays are written as .png");
  if (bgr.empty() || bgr.type() != CV_8UC3) throw InputError(what + "expected an 8-bit BGR image");
  const fs::path parent = fs::path(path).parent_path();
  std::error_code ec;
  if (!parent.empty() && !fs::is_directory(parent, ec)) throw InputError(what + "its folder does not exist");
  writeAtomically(path, [&](const std::string& file) {
    try {
      if (!cv::imwrite(file, bgr)) throw InputError(what + "the encoder failed (folder not writable, or disk full?)");
    } catch (const cv::Exception& e) { throw InputError(what + "the encoder failed (" + e.what() + ")"); }
    const cv::Mat back = cv::imread(file, cv::IMREAD_UNCHANGED); // a full disk may go unreported
    if (back.size() != bgr.size() || back.type() != bgr.type() || cv::norm(back, bgr, cv::NORM_INF) != 0)
      throw InputError(what + "the written file does not read back (disk full?)");
  });
}

} // namespace mtfn
