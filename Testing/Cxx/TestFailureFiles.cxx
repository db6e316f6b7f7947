// Failure injection into the binary inputs (Docs/BadInput.md): CTs (NRRD, NHDR, MetaImage,
// NIfTI, DICOM series), 2D images (PNG, TIFF, MetaImage) and Plus sequences (.igs.mha,
// tracker fields and image frames), each written valid by our own writer, then cut at
// several points and given corrupt header fields. Oracle, for every variant: the reader
// throws an InputError naming the file, or (a cut that removed nothing the reader needs,
// such as a gzip trailer byte) returns exactly the values written. Anything else - another
// exception, different values, a crash - fails.
#include "TestSupport.h"

#include "Core/Error.h"
#include "IO/ImageIO.h"
#include "IO/PlusSequence.h"
#include "IO/PlusSequenceImages.h"
#include "IO/VolumeIO.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <regex>
#include <sstream>

namespace {

namespace fs = std::filesystem;
using namespace mtfn;

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void save(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), std::streamsize(bytes.size()));
}

/// Cut points of a file of n bytes whose header ends at `headerEnd` (0: unknown).
std::vector<size_t> cutPoints(size_t n, size_t headerEnd) {
  std::vector<size_t> at{0, 1, 16, n / 4, n / 2, (3 * n) / 4, n - 1};
  if (headerEnd > 1) at.insert(at.end(), {headerEnd - 1, headerEnd, headerEnd + 1});
  std::vector<size_t> out;
  for (size_t a : at)
    if (a < n && std::find(out.begin(), out.end(), a) == out.end()) out.push_back(a);
  return out;
}

/// Where a text header ends: after "ElementDataFile = LOCAL\n" (MetaImage) or the blank
/// line (NRRD); NIfTI-1: 352 bytes.
size_t headerEnd(const std::string& bytes, const std::string& path) {
  const std::string meta = "ElementDataFile = LOCAL\n";
  if (const auto p = bytes.find(meta); p != std::string::npos) return p + meta.size();
  if (bytes.rfind("NRRD", 0) == 0) {
    if (const auto p = bytes.find("\n\n"); p != std::string::npos) return p + 2;
  }
  if (path.size() > 4 && path.substr(path.size() - 4) == ".nii") return 352;
  return 0;
}

/// Expect `read` to throw InputError naming `named`, or to succeed with `same()` true.
void expectRefusedOrExact(const std::function<void()>& read, const std::function<bool()>& same,
                          const std::string& named, const std::string& what) {
  try {
    read();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(named), std::string::npos) << what << ": message lacks the file: " << e.what();
    return;
  } catch (const std::exception& e) {
    ADD_FAILURE() << what << ": not an InputError: " << e.what();
    return;
  }
  EXPECT_TRUE(same()) << what << ": read without an error but with other values (a silent wrong answer)";
}

/// Expect `read` to throw InputError naming `named` (a corrupt header must never read).
void expectRefused(const std::function<void()>& read, const std::string& named, const std::string& what) {
  try {
    read();
    ADD_FAILURE() << what << ": accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(named), std::string::npos) << what << ": message lacks the file: " << e.what();
  } catch (const std::exception& e) { ADD_FAILURE() << what << ": not an InputError: " << e.what(); }
}

VolumeF testCt() {
  VolumeF v({23, 17, 11}, Vec3(0.7, 0.8, 1.5), Vec3(-10, 20, 30));
  for (size_t i = 0; i < v.voxels.size(); ++i) v.voxels[i] = static_cast<float>(int(i * 37 % 3001) - 1000);
  return v;
}

bool sameVolume(const VolumeF& a, const VolumeF& b) {
  return a.size == b.size && a.voxels == b.voxels && (a.spacing - b.spacing).cwiseAbs().maxCoeff() < 1e-6 &&
         (a.origin - b.origin).cwiseAbs().maxCoeff() < 1e-6;
}

// ------------------------------------------------------------------ CT volumes, cut short

TEST(FailureFiles, TruncatedCtAtEveryCutIsRefusedOrExact) {
  mtfn::test::TempDir dir;
  const VolumeF ct = testCt();
  struct Variant {
    std::string header, data; ///< data == header for one-file formats
    bool compress;
  };
  int cuts = 0;
  for (const Variant& v :
       {Variant{"a.nrrd", "a.nrrd", false}, Variant{"b.nrrd", "b.nrrd", true}, Variant{"c.nhdr", "c.raw.gz", true},
        Variant{"d.mha", "d.mha", false}, Variant{"e.mha", "e.mha", true}, Variant{"f.mhd", "f.raw", false},
        Variant{"g.mhd", "g.zraw", true}, Variant{"h.nii", "h.nii", false}, Variant{"i.nii.gz", "i.nii.gz", true}}) {
    const std::string header = dir.file(v.header), data = dir.file(v.data);
    writeVolume(ct, header, VoxelType::Int16, v.compress);
    const std::string bytes = slurp(data);
    for (size_t cut : cutPoints(bytes.size(), headerEnd(bytes, data))) {
      save(data, bytes.substr(0, cut));
      VolumeF got;
      expectRefusedOrExact([&] { got = readVolume(header); }, [&] { return sameVolume(got, ct); }, v.header,
                           v.data + " cut at " + std::to_string(cut) + " of " + std::to_string(bytes.size()));
      ++cuts;
    }
    save(data, bytes);
    EXPECT_TRUE(sameVolume(readVolume(header), ct)) << v.header << " restored";
  }
  EXPECT_GE(cuts, 70);
}

TEST(FailureFiles, DicomSeriesWithACutOrEmptySliceIsRefused) {
  mtfn::test::TempDir dir;
  const VolumeF ct = testCt();
  const std::string series = dir.file("series");
  writeDicomSeries(ct, series);
  std::vector<fs::path> slices;
  for (const auto& e : fs::directory_iterator(series)) slices.push_back(e.path());
  std::sort(slices.begin(), slices.end());
  ASSERT_EQ(slices.size(), 11u);
  const std::string bytes = slurp(slices[5].string());
  for (size_t cut : {size_t(0), size_t(128), bytes.size() / 2, bytes.size() - 1}) {
    save(slices[5].string(), bytes.substr(0, cut));
    VolumeF got;
    expectRefusedOrExact([&] { got = readVolume(series); }, [&] { return sameVolume(got, ct); }, series,
                         "slice 5 cut at " + std::to_string(cut));
  }
  save(slices[5].string(), std::string(bytes.size(), '\0'));
  expectRefused([&] { readVolume(series); }, series, "slice 5 zeroed");
}

// ------------------------------------------------------------------ CT volumes, corrupt headers

/// Replace the first match of `pattern` (whole line) in a text header by `line`.
std::string withHeaderLine(const std::string& bytes, const std::string& key, const std::string& line) {
  const size_t at = bytes.find(key);
  if (at == std::string::npos) return bytes; // the test asserts the key exists first
  const size_t end = bytes.find('\n', at);
  return bytes.substr(0, at) + line + bytes.substr(end);
}

TEST(FailureFiles, CorruptMetaImageHeaderFieldsAreRefused) {
  mtfn::test::TempDir dir;
  const std::string p = dir.file("ct.mha");
  writeVolume(testCt(), p, VoxelType::Int16, false);
  const std::string bytes = slurp(p);
  const std::vector<std::pair<std::string, std::string>> bad{
      {"DimSize", "DimSize = -23 17 11"},
      {"DimSize", "DimSize = 0 17 11"},
      {"DimSize", "DimSize = 23 17 12"}, // more voxels than the data holds
      {"DimSize", "DimSize = 2000000 2000000 2000000"},
      {"DimSize", "DimSize = 23 17"},
      {"DimSize", "DimSize = a b c"},
      {"ElementSpacing", "ElementSpacing = 0 0.8 1.5"},
      {"ElementSpacing", "ElementSpacing = -0.7 0.8 1.5"},
      {"ElementSpacing", "ElementSpacing = nan 0.8 1.5"},
      {"ElementSpacing", "ElementSpacing = inf 0.8 1.5"},
      {"ElementSpacing", "ElementSpacing = 1e999 0.8 1.5"},
      {"ElementType", "ElementType = MET_BANANA"},
      {"ElementType", "ElementType = MET_STRING"},
      {"ElementType", "ElementType = MET_DOUBLE"}, // 4x the data: the file is short
      {"NDims", "NDims = 0"},
      {"NDims", "NDims = 9"},
      {"NDims", "NDims = -3"},
      {"TransformMatrix", "TransformMatrix = 1 0 0 0 1 0 0 0 0"},
      {"TransformMatrix", "TransformMatrix = 2 0 0 0 1 0 0 0 1"},
      {"TransformMatrix", "TransformMatrix = nan 0 0 0 1 0 0 0 1"},
      {"Offset", "Offset = nan 0 0"},
      {"ElementDataFile", "ElementDataFile = missing.raw"},
  };
  for (const auto& [key, line] : bad) {
    ASSERT_NE(bytes.find(key), std::string::npos) << key;
    save(p, withHeaderLine(bytes, key, line));
    expectRefused([&] { readVolume(p); }, p, line);
  }
}

TEST(FailureFiles, CorruptCompressedMetaImageIsRefused) {
  mtfn::test::TempDir dir;
  const std::string p = dir.file("ct.mha");
  const VolumeF ct = testCt();
  writeVolume(ct, p, VoxelType::Int16, true);
  const std::string bytes = slurp(p);
  const size_t data = headerEnd(bytes, p);
  ASSERT_GT(data, 0u);
  // Flipped bits inside the zlib stream: the inflate fails or the checksum does not match.
  for (size_t at : {data + 2, data + (bytes.size() - data) / 2, bytes.size() - 3}) {
    std::string b = bytes;
    b[at] = char(b[at] ^ 0x5A);
    save(p, b);
    VolumeF got;
    expectRefusedOrExact([&] { got = readVolume(p); }, [&] { return sameVolume(got, ct); }, p,
                         "byte " + std::to_string(at) + " flipped");
  }
  save(p, withHeaderLine(bytes, "CompressedDataSize", "CompressedDataSize = 7"));
  expectRefused([&] { readVolume(p); }, p, "CompressedDataSize = 7");
}

TEST(FailureFiles, CorruptNrrdHeaderFieldsAreRefused) {
  mtfn::test::TempDir dir;
  const std::string p = dir.file("ct.nrrd");
  writeVolume(testCt(), p, VoxelType::Int16, false);
  const std::string bytes = slurp(p);
  const std::vector<std::pair<std::string, std::string>> bad{
      {"sizes:", "sizes: -23 17 11"},
      {"sizes:", "sizes: 0 17 11"},
      {"sizes:", "sizes: 23 17 12"},
      {"sizes:", "sizes: 2000000 2000000 2000000"},
      {"sizes:", "sizes: 23 17"},
      {"type:", "type: banana"},
      {"type:", "type: double"},
      {"dimension:", "dimension: 2"},
      {"dimension:", "dimension: 17"},
      {"encoding:", "encoding: banana"},
      {"space directions:", "space directions: (0,0,0) (0,0.8,0) (0,0,1.5)"},
      {"space directions:", "space directions: (nan,0,0) (0,0.8,0) (0,0,1.5)"},
      {"space directions:", "space directions: (0.7,0,0) (0.7,0.8,0) (0,0,1.5)"},
      {"space directions:", "space directions: none (0,0.8,0) (0,0,1.5)"},
      {"space origin:", "space origin: (nan,0,0)"},
      {"space origin:", "space origin: (1e999,0,0)"},
  };
  for (const auto& [key, line] : bad) {
    ASSERT_NE(bytes.find(key), std::string::npos) << key << " in\n" << bytes.substr(0, headerEnd(bytes, p));
    save(p, withHeaderLine(bytes, key, line));
    expectRefused([&] { readVolume(p); }, p, line);
  }
  // Raw bytes said to be gzip: zlib reads data without a gzip header as it is, so this one
  // may read, and then exactly.
  save(p, withHeaderLine(bytes, "encoding:", "encoding: gzip"));
  VolumeF got;
  expectRefusedOrExact([&] { got = readVolume(p); }, [&] { return sameVolume(got, testCt()); }, p, "encoding: gzip");
  // A detached header whose data file is missing.
  const std::string nhdr = dir.file("d.nhdr");
  writeVolume(testCt(), nhdr, VoxelType::Int16, false);
  fs::remove(dir.file("d.raw"));
  expectRefused([&] { readVolume(nhdr); }, nhdr, "missing data file");
}

/// Overwrite sizeof(T) bytes of the NIfTI-1 header at `offset` with `value` (little endian).
template <class T>
std::string patched(std::string bytes, size_t offset, T value) {
  std::memcpy(&bytes[offset], &value, sizeof(T));
  return bytes;
}

TEST(FailureFiles, CorruptNiftiHeaderFieldsAreRefused) {
  mtfn::test::TempDir dir;
  const std::string p = dir.file("ct.nii");
  writeVolume(testCt(), p, VoxelType::Int16, false);
  const std::string bytes = slurp(p);
  ASSERT_GE(bytes.size(), 352u);
  int32_t sizeofHdr = 0;
  std::memcpy(&sizeofHdr, bytes.data(), 4);
  ASSERT_EQ(sizeofHdr, 348) << "a little-endian NIfTI-1 file";
  const float nan = std::nanf(""), inf = std::numeric_limits<float>::infinity();
  // NIfTI-1 offsets: dim[8] int16 at 40, datatype int16 at 70, bitpix int16 at 72,
  // pixdim[8] float at 76, vox_offset float at 108, srow_x float[4] at 280.
  const std::vector<std::pair<std::string, std::string>> bad{
      {"dim[0] = 0", patched<int16_t>(bytes, 40, 0)},
      {"dim[0] = 9", patched<int16_t>(bytes, 40, 9)},
      {"dim[1] = -23", patched<int16_t>(bytes, 42, -23)},
      {"dim[1] = 0", patched<int16_t>(bytes, 42, 0)},
      {"dim[3] = 12 (data short)", patched<int16_t>(bytes, 46, 12)},
      {"dim[1..3] = 32767",
       patched<int16_t>(patched<int16_t>(patched<int16_t>(bytes, 42, 32767), 44, 32767), 46, 32767)},
      {"datatype = 9999", patched<int16_t>(bytes, 70, 9999)},
      {"datatype = float64 (data short)", patched<int16_t>(patched<int16_t>(bytes, 70, 64), 72, 64)},
      {"pixdim[1] = NaN", patched<float>(bytes, 80, nan)},
      {"pixdim[1] = inf", patched<float>(bytes, 80, inf)},
      {"pixdim[1] = 0", patched<float>(bytes, 80, 0.0f)},
      {"pixdim[1] = -0.7", patched<float>(bytes, 80, -0.7f)},
      {"vox_offset beyond the file", patched<float>(bytes, 108, 1e7f)},
      {"srow_x[0] = NaN", patched<float>(bytes, 280, nan)},
      {"srow_x = 0 (singular sform)",
       patched<float>(patched<float>(patched<float>(bytes, 280, 0.f), 284, 0.f), 288, 0.f)},
      {"sizeof_hdr = 0", patched<int32_t>(bytes, 0, 0)},
  };
  for (const auto& [what, b] : bad) {
    save(p, b);
    // A field the reader does not need (sizeof_hdr, when the magic says NIfTI-1) may be
    // ignored: then the volume must be exactly the one written, spacing included.
    VolumeF got;
    bool read = false;
    try {
      got = readVolume(p);
      read = true;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << what << ": " << e.what();
    } catch (const std::exception& e) { ADD_FAILURE() << what << ": not an InputError: " << e.what(); }
    if (read) {
      const bool harmless = sameVolume(got, testCt()) && (got.spacing - testCt().spacing).norm() < 1e-6;
      EXPECT_TRUE(harmless) << what << ": accepted, spacing " << got.spacing.transpose() << ", size " << got.size[0]
                            << "x" << got.size[1] << "x" << got.size[2];
    }
  }
}

// ------------------------------------------------------------------ 2D images

cv::Mat testImage() {
  cv::Mat m(37, 53, CV_32F);
  for (int v = 0; v < m.rows; ++v)
    for (int u = 0; u < m.cols; ++u) m.at<float>(v, u) = float((u * 7 + v * 13) % 251);
  return m;
}

TEST(FailureFiles, TruncatedImagesAtEveryCutAreRefusedOrExact) {
  mtfn::test::TempDir dir;
  const cv::Mat image = testImage();
  struct Variant {
    std::string name;
    ImageDepth depth;
  };
  int cuts = 0;
  for (const Variant& v :
       {Variant{"a.png", ImageDepth::UInt8}, Variant{"b.png", ImageDepth::UInt16}, Variant{"c.tif", ImageDepth::UInt8},
        Variant{"d.tiff", ImageDepth::UInt16}, Variant{"e.tif", ImageDepth::Float32},
        Variant{"f.mha", ImageDepth::Float32}, Variant{"g.mha", ImageDepth::UInt16}}) {
    const std::string p = dir.file(v.name);
    writeImage(image, p, v.depth);
    const std::string bytes = slurp(p);
    for (size_t cut : cutPoints(bytes.size(), headerEnd(bytes, p))) {
      save(p, bytes.substr(0, cut));
      cv::Mat got;
      expectRefusedOrExact([&] { got = readImage(p); },
                           [&] { return got.size() == image.size() && cv::norm(got, image, cv::NORM_INF) == 0; }, p,
                           v.name + " cut at " + std::to_string(cut) + " of " + std::to_string(bytes.size()));
      ++cuts;
    }
  }
  EXPECT_GE(cuts, 45);
}

TEST(FailureFiles, CorruptImageBytesAreRefusedOrExact) {
  mtfn::test::TempDir dir;
  const cv::Mat image = testImage();
  for (const std::string name : {"a.png", "b.tif"}) {
    const std::string p = dir.file(name);
    writeImage(image, p, ImageDepth::UInt8);
    const std::string bytes = slurp(p);
    // Every 97th byte flipped in turn: PNG's CRCs and zlib's Adler-32 catch most; TIFF has
    // no checksum over its pixels, so a flip inside them changes values and cannot be
    // detected by any reader: those cases are left out (counted) rather than checked.
    int uncheckable = 0;
    for (size_t at = 0; at < bytes.size(); at += 97) {
      std::string b = bytes;
      b[at] = char(b[at] ^ 0xFF);
      save(p, b);
      cv::Mat got;
      try {
        got = readImage(p);
      } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
        continue;
      } catch (const std::exception& e) {
        ADD_FAILURE() << name << " byte " << at << ": not an InputError: " << e.what();
        continue;
      }
      const bool exact = got.size() == image.size() && cv::norm(got, image, cv::NORM_INF) == 0;
      if (!exact) {
        EXPECT_EQ(name, "b.tif") << "byte " << at << ": a corrupt PNG read as other values";
        ++uncheckable;
      }
    }
    std::printf("[ figure ] %s: %d single-byte corruptions read as other values (no checksum in the format)\n",
                name.c_str(), uncheckable);
  }
}

TEST(FailureFiles, CorruptImageHeadersAreRefused) {
  mtfn::test::TempDir dir;
  const std::string p = dir.file("im.mha");
  writeImage(testImage(), p, ImageDepth::Float32);
  const std::string bytes = slurp(p);
  for (const auto& [key, line] :
       std::vector<std::pair<std::string, std::string>>{{"DimSize", "DimSize = 53 38"},
                                                        {"DimSize", "DimSize = 0 37"},
                                                        {"DimSize", "DimSize = -53 37"},
                                                        {"ElementSpacing", "ElementSpacing = nan 1"},
                                                        {"ElementType", "ElementType = MET_BANANA"},
                                                        {"NDims", "NDims = 1"}}) {
    ASSERT_NE(bytes.find(key), std::string::npos) << key;
    save(p, withHeaderLine(bytes, key, line));
    expectRefused([&] { readImage(p); }, p, line);
  }
  // PNG: the IHDR's width set to 0 and to 2^31 - 1 (its CRC then fails too).
  const std::string png = dir.file("im.png");
  writeImage(testImage(), png, ImageDepth::UInt8);
  const std::string pbytes = slurp(png);
  for (const uint32_t w : {0u, 0x7FFFFFFFu}) {
    std::string b = pbytes;
    const unsigned char be[4] = {uint8_t(w >> 24), uint8_t(w >> 16), uint8_t(w >> 8), uint8_t(w)};
    std::memcpy(&b[16], be, 4);
    save(png, b);
    expectRefused([&] { readImage(png); }, png, "PNG width " + std::to_string(w));
  }
}

// ------------------------------------------------------------------ Plus sequences

PlusSequence trackerTrack(int frames) {
  PlusSequence seq;
  seq.frameCount = frames;
  auto& t = seq.transforms["NeedleToTracker"];
  for (int f = 0; f < frames; ++f) {
    seq.timestamps.push_back(10 + 0.05 * f);
    Mat4 m = Mat4::Identity();
    m.topRightCorner<3, 1>() = Vec3(f, 2 * f, -f);
    t.matrices.push_back(m);
    t.status.push_back("OK");
  }
  return seq;
}

cv::Mat frameOf(int f) {
  cv::Mat m(24, 32, CV_8UC1);
  for (int i = 0; i < 24 * 32; ++i) m.at<uint8_t>(i / 32, i % 32) = uint8_t(f * 31 + i);
  return m;
}

/// Every frame of a Plus sequence with images; throws what the reader throws.
std::vector<cv::Mat> readAllFrames(const std::string& path) {
  PlusImageReader reader(path);
  std::vector<cv::Mat> frames;
  cv::Mat m;
  while (reader.next(m)) frames.push_back(m.clone());
  return frames;
}

TEST(FailureFiles, TruncatedPlusSequenceAtEveryCutIsRefusedOrExact) {
  mtfn::test::TempDir dir;
  const PlusSequence seq = trackerTrack(6);
  int cuts = 0;
  for (const bool compress : {false, true}) {
    const std::string p = dir.file(compress ? "z.igs.mha" : "raw.igs.mha");
    writePlusSequenceWithImages(seq, 32, 24, CV_8UC1, Vec3(0.3, 0.3, 1), frameOf, p, compress);
    const std::string bytes = slurp(p);
    const size_t header = headerEnd(bytes, p);
    ASSERT_GT(header, 0u);
    for (size_t cut : cutPoints(bytes.size(), header)) {
      save(p, bytes.substr(0, cut));
      const std::string what = p + " cut at " + std::to_string(cut) + " of " + std::to_string(bytes.size());
      // The tracker fields: a header cut anywhere has lost its ElementDataFile line.
      PlusSequence got;
      expectRefusedOrExact([&] { got = readPlusSequence(p); },
                           [&] {
                             return got.frameCount == 6 && got.timestamps == seq.timestamps &&
                                    got.transforms.at("NeedleToTracker").matrices ==
                                        seq.transforms.at("NeedleToTracker").matrices;
                           },
                           p, what + " (tracker fields)");
      // The frames: all six exactly, or an InputError (possibly after the frames before the cut).
      std::vector<cv::Mat> frames;
      expectRefusedOrExact([&] { frames = readAllFrames(p); },
                           [&] {
                             if (frames.size() != 6) return false;
                             for (int f = 0; f < 6; ++f)
                               if (cv::norm(frames[f], frameOf(f), cv::NORM_INF) != 0) return false;
                             return true;
                           },
                           p, what + " (frames)");
      ++cuts;
    }
  }
  EXPECT_GE(cuts, 16);
}

TEST(FailureFiles, CorruptPlusSequenceHeaderFieldsAreRefused) {
  mtfn::test::TempDir dir;
  const std::string p = dir.file("s.igs.mha");
  writePlusSequenceWithImages(trackerTrack(4), 32, 24, CV_8UC1, Vec3(0.3, 0.3, 1), frameOf, p, false);
  const std::string bytes = slurp(p);
  const auto frames = [&] { readAllFrames(p); };
  const auto tracker = [&] { readPlusSequence(p); };
  struct Bad {
    std::string key, line;
    std::function<void()> read;
  };
  const std::vector<Bad> bad{
      {"DimSize", "DimSize = 32 24 5", frames},  // a frame more than the data holds
      {"DimSize", "DimSize = 32 24 3", tracker}, // frame 3's fields outside DimSize
      {"DimSize", "DimSize = -32 24 4", frames},
      {"DimSize", "DimSize = 32 24", frames},
      {"DimSize", "DimSize = 99999 99999 4", frames},
      {"ElementType", "ElementType = MET_BANANA", frames},
      {"ElementType", "ElementType = MET_USHORT", frames}, // twice the bytes: the data is short
      {"ElementNumberOfChannels", "ElementNumberOfChannels = 9", frames},
      {"ElementNumberOfChannels", "ElementNumberOfChannels = 3", frames},
      {"CompressedData", "CompressedData = True", frames}, // raw bytes that do not inflate
      {"ElementDataFile", "ElementDataFile = frames.raw", frames},
      {"Seq_Frame0001_NeedleToTrackerTransform =",
       "Seq_Frame0001_NeedleToTrackerTransform = 2 0 0 1 0 2 0 2 0 0 2 -1 0 0 0 1", tracker}, // scaled
      {"Seq_Frame0001_NeedleToTrackerTransform =",
       "Seq_Frame0001_NeedleToTrackerTransform = 1 0 0 1 0 1 0 2 0 0 1 -1 0 0 0", tracker}, // 15 numbers
      {"Seq_Frame0001_NeedleToTrackerTransform =",
       "Seq_Frame0001_NeedleToTrackerTransform = nan 0 0 1 0 1 0 2 0 0 1 -1 0 0 0 1", tracker},
      {"Seq_Frame0002_Timestamp", "Seq_Frame0002_Timestamp = banana", tracker},
      {"Seq_Frame0002_Timestamp", "Seq_Frame0002_Timestamp = nan", tracker},
      {"Seq_Frame0002_Timestamp", "Seq_Frame0002_Timestamp = 1e999", tracker},
  };
  for (const Bad& b : bad) {
    ASSERT_NE(bytes.find(b.key), std::string::npos) << b.key;
    save(p, withHeaderLine(bytes, b.key, b.line));
    expectRefused(b.read, p, b.line);
  }
}

} // namespace
