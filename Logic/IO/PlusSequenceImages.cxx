#include "IO/PlusSequenceImages.h"

#include "Core/Error.h"
#include "IO/AtomicFile.h"
#include "IO/PlusSequenceHeader.h"

#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>

namespace mtfn {

namespace {

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return {};
  const auto b = s.find_last_not_of(" \t\r");
  return s.substr(a, b - a + 1);
}

int depthOf(const std::string& type) {
  if (type == "MET_UCHAR") return CV_8U;
  if (type == "MET_CHAR") return CV_8S;
  if (type == "MET_USHORT") return CV_16U;
  if (type == "MET_SHORT") return CV_16S;
  if (type == "MET_INT") return CV_32S;
  if (type == "MET_FLOAT") return CV_32F;
  if (type == "MET_DOUBLE") return CV_64F;
  return -1;
}

bool isTrue(const std::string& v) { return v == "True" || v == "true" || v == "TRUE" || v == "1"; }

} // namespace

size_t PlusImageLayout::frameBytes() const {
  return size_t(width) * size_t(height) * size_t(channels) * CV_ELEM_SIZE1(depth);
}

PlusImageLayout readPlusImageLayout(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open the file (missing or unreadable)");
  PlusImageLayout L;
  L.path = path;
  auto fail = [&](int line, const std::string& what) {
    throw InputError(path + ": line " + std::to_string(line) + ": " + what);
  };
  std::string raw, elementType;
  int lineNo = 0;
  bool sawData = false;
  std::vector<std::pair<int, bool>> statuses;
  static const std::string kPrefix = "Seq_Frame", kStatus = "_ImageStatus";
  while (std::getline(in, raw)) {
    ++lineNo;
    const std::string line = trim(raw);
    if (line.empty()) continue;
    const auto eq = line.find('=');
    if (eq == std::string::npos) fail(lineNo, "expected 'Key = Value' in the header");
    const std::string key = trim(line.substr(0, eq)), value = trim(line.substr(eq + 1));
    if (key == "ElementDataFile") {
      if (value != "LOCAL")
        fail(lineNo, "field 'ElementDataFile' is '" + value + "': only LOCAL (data in the same file) is read");
      sawData = true;
      L.dataOffset = static_cast<uint64_t>(in.tellg());
      break;
    }
    if (key == "DimSize") {
      std::istringstream s(value);
      std::vector<long> d;
      for (std::string t; s >> t;) {
        char* end = nullptr;
        const long x = std::strtol(t.c_str(), &end, 10);
        if (*end || x < 0) fail(lineNo, "field 'DimSize': '" + t + "' is not a non-negative integer");
        d.push_back(x);
      }
      if (d.size() == 4 && d[2] == 1) d.erase(d.begin() + 2);
      if (d.size() != 3) fail(lineNo, "field 'DimSize' must be W H N (or W H 1 N), got '" + value + "'");
      if (d[0] > 65535 || d[1] > 65535) fail(lineNo, "field 'DimSize': frames larger than 65535 pixels");
      L.width = int(d[0]);
      L.height = int(d[1]);
      L.frames = int(d[2]);
    } else if (key == "ElementType") {
      elementType = value;
    } else if (key == "ElementNumberOfChannels") {
      L.channels = std::atoi(value.c_str());
      if (L.channels < 1 || L.channels > 4) fail(lineNo, "field 'ElementNumberOfChannels' is '" + value + "' (1 to 4)");
    } else if (key == "CompressedData") {
      L.compressed = isTrue(value);
    } else if (key == "BinaryDataByteOrderMSB" || key == "ElementByteOrderMSB") {
      L.bigEndian = isTrue(value);
    } else if (key == "ElementSpacing") {
      std::istringstream s(value);
      double a = 1, b = 1;
      s >> a >> b;
      if (!(a > 0) || !(b > 0) || !std::isfinite(a) || !std::isfinite(b))
        fail(lineNo, "field 'ElementSpacing' is not positive");
      L.spacing = Vec3(a, b, 1);
    } else if (key == "UltrasoundImageOrientation") {
      L.orientation = value;
    } else if (key.compare(0, kPrefix.size(), kPrefix) == 0 && key.size() > kStatus.size() &&
               key.compare(key.size() - kStatus.size(), kStatus.size(), kStatus) == 0) {
      statuses.emplace_back(std::atoi(key.c_str() + kPrefix.size()), value != "INVALID");
    }
  }
  if (!sawData) throw InputError(path + ": no 'ElementDataFile' line: not a (complete) MetaImage/Plus sequence header");
  L.frameValid.assign(size_t(L.frames), true);
  for (const auto& [f, ok] : statuses)
    if (f >= 0 && f < L.frames) L.frameValid[size_t(f)] = ok;
  if (!L.hasImages()) return L;
  L.depth = depthOf(elementType);
  if (L.depth < 0)
    throw InputError(path + ": field 'ElementType' is '" + elementType +
                     "', not a pixel type (MET_UCHAR, MET_USHORT, ...)");
  if (!L.compressed) {
    const uint64_t need = L.dataOffset + uint64_t(L.frames) * L.frameBytes();
    const uint64_t have = std::filesystem::file_size(path);
    if (have < need)
      throw InputError(path + ": the pixel data holds " + std::to_string(have - L.dataOffset) + " bytes, " +
                       std::to_string(L.frames) + " frames of " + std::to_string(L.width) + "x" +
                       std::to_string(L.height) + " need " + std::to_string(need - L.dataOffset));
  }
  return L;
}

struct PlusImageReader::Inflater {
  z_stream z{};
  std::vector<uint8_t> input = std::vector<uint8_t>(256 * 1024);
  bool ended = false;
  Inflater() {
    if (inflateInit(&z) != Z_OK) throw ProcessingError("zlib: inflateInit failed");
  }
  ~Inflater() { inflateEnd(&z); }
};

PlusImageReader::PlusImageReader(const std::string& path) : layout_(readPlusImageLayout(path)) { rewind(); }

PlusImageReader::~PlusImageReader() = default;

void PlusImageReader::rewind() {
  in_ = std::ifstream(layout_.path, std::ios::binary);
  if (!in_) throw InputError(layout_.path + ": cannot open the file (missing or unreadable)");
  in_.seekg(static_cast<std::streamoff>(layout_.dataOffset));
  zip_.reset();
  if (layout_.compressed) zip_ = std::make_unique<Inflater>();
  next_ = 0;
}

bool PlusImageReader::next(cv::Mat& frame) {
  if (!layout_.hasImages() || next_ >= layout_.frames) return false;
  frame.create(layout_.height, layout_.width, CV_MAKETYPE(layout_.depth, layout_.channels));
  const size_t bytes = layout_.frameBytes();
  const std::string where = layout_.path + ": frame " + std::to_string(next_) + ": ";
  if (!zip_) {
    in_.read(reinterpret_cast<char*>(frame.data), static_cast<std::streamsize>(bytes));
    if (size_t(in_.gcount()) != bytes) throw InputError(where + "the pixel data ends early");
  } else {
    z_stream& z = zip_->z;
    z.next_out = frame.data;
    z.avail_out = static_cast<uInt>(bytes);
    while (z.avail_out > 0) {
      if (z.avail_in == 0) {
        in_.read(reinterpret_cast<char*>(zip_->input.data()), static_cast<std::streamsize>(zip_->input.size()));
        z.next_in = zip_->input.data();
        z.avail_in = static_cast<uInt>(in_.gcount());
        if (z.avail_in == 0) throw InputError(where + "the compressed pixel data ends early");
      }
      const int rc = inflate(&z, Z_NO_FLUSH);
      if (rc == Z_STREAM_END && z.avail_out > 0) throw InputError(where + "the compressed pixel data ends early");
      if (rc != Z_OK && rc != Z_STREAM_END && rc != Z_BUF_ERROR)
        throw InputError(where + "the compressed pixel data does not inflate (zlib: " + (z.msg ? z.msg : "error") +
                         ")");
    }
  }
  const size_t s1 = CV_ELEM_SIZE1(layout_.depth);
  if (layout_.bigEndian && s1 > 1)
    for (size_t i = 0; i < bytes; i += s1) std::reverse(frame.data + i, frame.data + i + s1);
  ++next_;
  return true;
}

void writePlusSequenceWithImages(const PlusSequence& seq, int width, int height, int type, const Vec3& spacing,
                                 const std::function<cv::Mat(int)>& frameAt, const std::string& path, bool compress) {
  if (seq.timestamps.size() != static_cast<size_t>(seq.frameCount))
    throw InputError("cannot write " + path + ": " + std::to_string(seq.timestamps.size()) + " timestamps for " +
                     std::to_string(seq.frameCount) + " frames");
  const char* met = metaElementType(CV_MAT_DEPTH(type));
  if (!met || width <= 0 || height <= 0 || CV_MAT_CN(type) > 4)
    throw InputError("cannot write " + path + ": unsupported image type or size");
  const size_t frameBytes = size_t(width) * height * CV_ELEM_SIZE(type);
  // The pixel data first (compressed in memory: the header states its size).
  std::vector<uint8_t> data;
  std::vector<bool> valid(size_t(seq.frameCount), false);
  z_stream z{};
  if (compress && deflateInit(&z, 1) != Z_OK) throw ProcessingError("zlib: deflateInit failed");
  std::vector<uint8_t> zeros(frameBytes, 0), out(1 << 20);
  for (int f = 0; f < seq.frameCount; ++f) {
    cv::Mat m = frameAt(f);
    const uint8_t* p = zeros.data();
    cv::Mat cont;
    if (!m.empty()) {
      if (m.cols != width || m.rows != height || m.type() != type) {
        if (compress) deflateEnd(&z);
        throw InputError("cannot write " + path + ": frame " + std::to_string(f) + " is " + std::to_string(m.cols) +
                         "x" + std::to_string(m.rows) + " of another size or type than the sequence's " +
                         std::to_string(width) + "x" + std::to_string(height));
      }
      cont = m.isContinuous() ? m : m.clone();
      p = cont.data;
      valid[size_t(f)] = true;
    }
    if (!compress) {
      data.insert(data.end(), p, p + frameBytes);
      continue;
    }
    z.next_in = const_cast<uint8_t*>(p);
    z.avail_in = static_cast<uInt>(frameBytes);
    const int flush = f + 1 == seq.frameCount ? Z_FINISH : Z_NO_FLUSH;
    do {
      z.next_out = out.data();
      z.avail_out = static_cast<uInt>(out.size());
      deflate(&z, flush);
      data.insert(data.end(), out.data(), out.data() + (out.size() - z.avail_out));
    } while (z.avail_out == 0 || (flush == Z_FINISH && z.avail_in > 0));
  }
  if (compress) {
    if (seq.frameCount == 0) {
      z.avail_in = 0;
      z.next_out = out.data();
      z.avail_out = static_cast<uInt>(out.size());
      deflate(&z, Z_FINISH);
      data.insert(data.end(), out.data(), out.data() + (out.size() - z.avail_out));
    }
    deflateEnd(&z);
  }
  std::ostringstream s;
  writePlusHeaderTop(s, width, height, seq.frameCount, type, spacing, compress, data.size());
  for (int f = 0; f < seq.frameCount; ++f) {
    std::map<std::string, std::pair<Mat4, std::string>> transforms;
    for (const auto& [name, t] : seq.transforms) {
      if (t.matrices.size() != size_t(seq.frameCount) || t.status.size() != t.matrices.size())
        throw InputError("cannot write " + path + ": transform '" + name +
                         "' does not have one matrix and status per frame");
      if (t.status[size_t(f)] != "ABSENT") transforms[name] = {t.matrices[size_t(f)], t.status[size_t(f)]};
    }
    writePlusFrameFields(s, f, transforms, seq.timestamps[size_t(f)], valid[size_t(f)]);
  }
  s << "ElementDataFile = LOCAL\n";
  const std::string header = s.str();
  writeAtomically(path, [&](const std::string& tmp) {
    std::ofstream o(tmp, std::ios::binary);
    o.write(header.data(), std::streamsize(header.size()));
    o.write(reinterpret_cast<const char*>(data.data()), std::streamsize(data.size()));
    o.close(); // the buffered tail is written here: a full disk shows only after it
    if (!o) throw InputError("cannot write " + path + ": write failed (disk full?)");
  });
}

} // namespace mtfn
