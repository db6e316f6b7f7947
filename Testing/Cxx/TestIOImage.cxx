// 2D image I/O (Logic/IO/ImageIO.h). Oracles: PNG, TIFF and MetaImage files built
// byte by byte here from the format specifications (stored-deflate PNG, uncompressed
// TIFF), so the reader is checked against known pixel values and not only against our
// own writer; the stored bit depth of written files read back from their headers;
// round trips bit-exact on non-square images (a transposition would show).
#include "TestSupport.h"

#include "Core/Error.h"
#include "IO/ImageIO.h"
#include "IO/VolumeIO.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <functional>
#include <sstream>
#include <vector>

namespace fs = std::filesystem;
using mtfn::ImageDepth;
using mtfn::InputError;

namespace {

using Bytes = std::vector<std::uint8_t>;

void writeFile(const std::string& path, const Bytes& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

Bytes readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void putBE32(Bytes& b, std::uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) b.push_back(static_cast<std::uint8_t>(v >> s));
}

std::uint32_t crc32(const std::uint8_t* p, size_t n) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (size_t i = 0; i < n; ++i) {
    c ^= p[i];
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
  }
  return c ^ 0xFFFFFFFFu;
}

void pngChunk(Bytes& png, const char* type, const Bytes& data) {
  putBE32(png, static_cast<std::uint32_t>(data.size()));
  Bytes body(type, type + 4);
  body.insert(body.end(), data.begin(), data.end());
  png.insert(png.end(), body.begin(), body.end());
  putBE32(png, crc32(body.data(), body.size()));
}

/// A PNG (PNG spec, ISO 15948) from samples in row order: colour type 0 grey, 2 RGB,
/// 4 grey+alpha, 6 RGBA; 8- or 16-bit (big-endian) samples; zlib "stored" blocks.
Bytes makePng(int w, int h, int colourType, int bitDepth, const std::vector<std::uint32_t>& samples) {
  const int channels = colourType == 0 ? 1 : colourType == 2 ? 3 : colourType == 4 ? 2 : 4;
  Bytes raw;
  size_t s = 0;
  for (int y = 0; y < h; ++y) {
    raw.push_back(0); // filter: none
    for (int x = 0; x < w * channels; ++x, ++s) {
      if (bitDepth == 16) raw.push_back(static_cast<std::uint8_t>(samples[s] >> 8));
      raw.push_back(static_cast<std::uint8_t>(samples[s]));
    }
  }
  Bytes z = {0x78, 0x01};
  for (size_t at = 0; at < raw.size() || at == 0;) {
    const size_t n = std::min<size_t>(65535, raw.size() - at);
    const bool last = at + n == raw.size();
    z.push_back(last ? 1 : 0);
    z.push_back(static_cast<std::uint8_t>(n));
    z.push_back(static_cast<std::uint8_t>(n >> 8));
    z.push_back(static_cast<std::uint8_t>(~n));
    z.push_back(static_cast<std::uint8_t>(~n >> 8));
    z.insert(z.end(), raw.begin() + static_cast<long>(at), raw.begin() + static_cast<long>(at + n));
    at += n;
    if (last) break;
  }
  std::uint32_t a = 1, b = 0; // Adler-32
  for (const std::uint8_t c : raw) {
    a = (a + c) % 65521;
    b = (b + a) % 65521;
  }
  putBE32(z, (b << 16) | a);

  Bytes png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  Bytes ihdr;
  putBE32(ihdr, static_cast<std::uint32_t>(w));
  putBE32(ihdr, static_cast<std::uint32_t>(h));
  ihdr.insert(ihdr.end(), {static_cast<std::uint8_t>(bitDepth), static_cast<std::uint8_t>(colourType), 0, 0, 0});
  pngChunk(png, "IHDR", ihdr);
  pngChunk(png, "IDAT", z);
  pngChunk(png, "IEND", {});
  return png;
}

/// An uncompressed little-endian grey TIFF (TIFF 6.0) with one or more pages of
/// 16-bit samples.
Bytes makeTiff16(int w, int h, const std::vector<std::vector<std::uint16_t>>& pages) {
  Bytes t = {'I', 'I', 42, 0, 0, 0, 0, 0};
  auto put16 = [&t](size_t at, std::uint16_t v) {
    t[at] = v & 0xFF;
    t[at + 1] = v >> 8;
  };
  auto put32 = [&t](size_t at, std::uint32_t v) {
    for (int i = 0; i < 4; ++i) t[at + i] = (v >> (8 * i)) & 0xFF;
  };
  size_t linkAt = 4; // where the offset of the next IFD goes
  for (const auto& page : pages) {
    const size_t data = t.size();
    for (const std::uint16_t v : page)
      t.insert(t.end(), {static_cast<std::uint8_t>(v), static_cast<std::uint8_t>(v >> 8)});
    const size_t ifd = t.size();
    put32(linkAt, static_cast<std::uint32_t>(ifd));
    const std::uint32_t entries[][3] = {{256, 4, std::uint32_t(w)},
                                        {257, 4, std::uint32_t(h)},
                                        {258, 3, 16},
                                        {259, 3, 1},
                                        {262, 3, 1},
                                        {273, 4, std::uint32_t(data)},
                                        {277, 3, 1},
                                        {278, 4, std::uint32_t(h)},
                                        {279, 4, std::uint32_t(page.size() * 2)}};
    const int n = sizeof entries / sizeof entries[0];
    t.resize(ifd + 2 + 12 * n + 4, 0);
    put16(ifd, n);
    for (int e = 0; e < n; ++e) {
      const size_t at = ifd + 2 + 12 * e;
      put16(at, static_cast<std::uint16_t>(entries[e][0]));
      put16(at + 2, static_cast<std::uint16_t>(entries[e][1]));
      put32(at + 4, 1);
      if (entries[e][1] == 3) put16(at + 8, static_cast<std::uint16_t>(entries[e][2]));
      else put32(at + 8, entries[e][2]);
    }
    linkAt = ifd + 2 + 12 * n;
  }
  return t;
}

/// BitsPerSample (tag 258) and SampleFormat (tag 339, 1 = unsigned, 3 = float) of the
/// first page of a little-endian TIFF.
std::pair<int, int> tiffSampleType(const Bytes& t) {
  auto rd16 = [&t](size_t at) { return t[at] | (t[at + 1] << 8); };
  auto rd32 = [&t](size_t at) {
    return std::uint32_t(t[at]) | (t[at + 1] << 8) | (t[at + 2] << 16) | (std::uint32_t(t[at + 3]) << 24);
  };
  EXPECT_EQ(t.at(0), 'I') << "test parser reads little-endian TIFF only";
  const std::uint32_t ifd = rd32(4);
  int bits = 0, format = 1;
  for (int e = 0, n = rd16(ifd); e < n; ++e) {
    const size_t at = ifd + 2 + 12 * e;
    if (rd16(at) == 258) bits = rd16(at + 8);
    if (rd16(at) == 339) format = rd16(at + 8);
  }
  return {bits, format};
}

cv::Mat pattern(int w, int h, const std::function<float(int u, int v)>& f) {
  cv::Mat m(h, w, CV_32F);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) m.at<float>(v, u) = f(u, v);
  return m;
}

void expectBitExact(const cv::Mat& got, const cv::Mat& want) {
  ASSERT_EQ(got.type(), CV_32FC1);
  ASSERT_EQ(got.rows, want.rows);
  ASSERT_EQ(got.cols, want.cols);
  for (int v = 0; v < want.rows; ++v)
    ASSERT_EQ(0, std::memcmp(got.ptr<float>(v), want.ptr<float>(v), want.cols * sizeof(float))) << "row " << v;
}

using mtfn::test::expectInputError;

constexpr int W = 37, H = 23; // non-square, odd: a swapped u/v or stride shows

// ------------------------------------------------------------ reading known files

TEST(IOImage, HandMadePngGreyGivesKnownValues) {
  mtfn::test::TempDir dir;
  for (const int depth : {8, 16}) {
    std::vector<std::uint32_t> s(W * H);
    for (int i = 0; i < W * H; ++i) s[i] = depth == 8 ? (i * 7) % 256 : (i * 4099u + 0x1234u) % 65536u;
    const std::string path = dir.file("grey" + std::to_string(depth) + ".png");
    writeFile(path, makePng(W, H, 0, depth, s));
    const cv::Mat m = mtfn::readImage(path);
    ASSERT_EQ(m.type(), CV_32FC1);
    ASSERT_EQ(m.cols, W);
    ASSERT_EQ(m.rows, H);
    for (int v = 0; v < H; ++v)
      for (int u = 0; u < W; ++u) ASSERT_EQ(m.at<float>(v, u), static_cast<float>(s[v * W + u])) << u << "," << v;
  }
}

TEST(IOImage, HandMadeColourPngOnlyWhenGrey) {
  mtfn::test::TempDir dir;
  std::vector<std::uint32_t> rgb, rgba, rgbDiff, rgbaClear;
  for (int i = 0; i < W * H; ++i) {
    const std::uint32_t g = (i * 11) % 256;
    rgb.insert(rgb.end(), {g, g, g});
    rgba.insert(rgba.end(), {g, g, g, 255});
    rgbDiff.insert(rgbDiff.end(), {g, g, i == 100 ? (g + 1) % 256 : g});
    rgbaClear.insert(rgbaClear.end(), {g, g, g, i == 5 ? 0u : 255u});
  }
  const std::string pRgb = dir.file("rgb.png"), pRgba = dir.file("rgba.png");
  writeFile(pRgb, makePng(W, H, 2, 8, rgb));
  writeFile(pRgba, makePng(W, H, 6, 8, rgba));
  for (const auto& p : {pRgb, pRgba}) {
    const cv::Mat m = mtfn::readImage(p);
    ASSERT_EQ(m.type(), CV_32FC1);
    EXPECT_EQ(m.at<float>(3, 10), static_cast<float>(((3 * W + 10) * 11) % 256)) << p;
  }
  const std::string pDiff = dir.file("colour.png"), pClear = dir.file("clear.png");
  writeFile(pDiff, makePng(W, H, 2, 8, rgbDiff));
  writeFile(pClear, makePng(W, H, 6, 8, rgbaClear));
  expectInputError([&] { mtfn::readImage(pDiff); }, pDiff, "channels differ");
  expectInputError([&] { mtfn::readImage(pClear); }, pClear, "transparency");
}

TEST(IOImage, HandMadeTiff16GivesKnownValues) {
  mtfn::test::TempDir dir;
  std::vector<std::uint16_t> page(W * H);
  for (int i = 0; i < W * H; ++i) page[i] = static_cast<std::uint16_t>(65535 - i * 61);
  const std::string path = dir.file("hand.tif");
  writeFile(path, makeTiff16(W, H, {page}));
  const cv::Mat m = mtfn::readImage(path);
  ASSERT_EQ(m.cols, W);
  ASSERT_EQ(m.rows, H);
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) ASSERT_EQ(m.at<float>(v, u), static_cast<float>(page[v * W + u]));
  // A multi-page TIFF is a 3D stack.
  const std::string stack = dir.file("stack.tiff");
  writeFile(stack, makeTiff16(W, H, {page, page, page}));
  expectInputError([&] { mtfn::readImage(stack); }, stack, "3 pages");
}

TEST(IOImage, HandMadeMetaImageAnyScalarType) {
  mtfn::test::TempDir dir;
  const double d[6] = {-1.5, 0.25, 1e10, -3e-7, 42, 7};
  const std::int8_t c[6] = {-128, -1, 0, 1, 100, 127};
  const std::string pd = dir.file("double.mha"), pc = dir.file("char.mha");
  {
    std::ofstream o(pd, std::ios::binary);
    o << "ObjectType = Image\nNDims = 2\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
         "DimSize = 3 2\nElementType = MET_DOUBLE\nElementDataFile = LOCAL\n";
    o.write(reinterpret_cast<const char*>(d), sizeof d);
  }
  {
    std::ofstream o(pc, std::ios::binary);
    o << "ObjectType = Image\nNDims = 2\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
         "DimSize = 3 2\nElementType = MET_CHAR\nElementDataFile = LOCAL\n";
    o.write(reinterpret_cast<const char*>(c), sizeof c);
  }
  const cv::Mat md = mtfn::readImage(pd), mc = mtfn::readImage(pc);
  ASSERT_EQ(md.cols, 3);
  ASSERT_EQ(md.rows, 2);
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(md.at<float>(i / 3, i % 3), static_cast<float>(d[i]));
    EXPECT_EQ(mc.at<float>(i / 3, i % 3), static_cast<float>(c[i]));
  }
}

// ------------------------------------------------------------------ round trips

struct ImageCase {
  const char* file;
  ImageDepth depth;
  int pngBits;  // stored PNG bit depth to check in IHDR (0: not a PNG)
  int tiffBits; // stored TIFF BitsPerSample (0: not a TIFF)
};

class IOImageRoundTrip : public testing::TestWithParam<ImageCase> {};

TEST_P(IOImageRoundTrip, BitExactAndStoredDepth) {
  const ImageCase& c = GetParam();
  mtfn::test::TempDir dir;
  const cv::Mat img = pattern(W, H, [&](int u, int v) -> float {
    const int n = v * W + u;
    switch (c.depth) {
      case ImageDepth::UInt8: return static_cast<float>((n * 13) % 256);
      case ImageDepth::UInt16: return static_cast<float>((n * 2741) % 65536);
      case ImageDepth::Float32: break;
    }
    return static_cast<float>(std::sin(0.1 * n) * std::pow(10.0, n % 9 - 4));
  });
  const std::string path = dir.file(c.file);
  mtfn::writeImage(img, path, c.depth);
  expectBitExact(mtfn::readImage(path), img);
  const Bytes bytes = readFile(path);
  if (c.pngBits) {
    ASSERT_GT(bytes.size(), 26u);
    EXPECT_EQ(bytes[24], c.pngBits) << "IHDR bit depth";
    EXPECT_EQ(bytes[25], 0) << "IHDR colour type grey";
  }
  if (c.tiffBits) {
    const auto [bits, format] = tiffSampleType(bytes);
    EXPECT_EQ(bits, c.tiffBits);
    EXPECT_EQ(format, c.depth == ImageDepth::Float32 ? 3 : 1);
  }
  for (const auto& e : fs::directory_iterator(dir.path()))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << "temporary file left";
}

INSTANTIATE_TEST_SUITE_P(
    Formats, IOImageRoundTrip,
    testing::Values(ImageCase{"a.png", ImageDepth::UInt8, 8, 0}, ImageCase{"a.png", ImageDepth::UInt16, 16, 0},
                    ImageCase{"a.tif", ImageDepth::UInt8, 0, 8}, ImageCase{"a.tif", ImageDepth::UInt16, 0, 16},
                    ImageCase{"a.tiff", ImageDepth::Float32, 0, 32}, ImageCase{"a.mha", ImageDepth::Float32, 0, 0},
                    ImageCase{"a.mha", ImageDepth::UInt16, 0, 0}, ImageCase{"a.mhd", ImageDepth::Float32, 0, 0}),
    [](const testing::TestParamInfo<ImageCase>& p) {
      std::string n = p.param.file;
      n[1] = '_';
      return n + (p.param.depth == ImageDepth::UInt8 ? "_8" : p.param.depth == ImageDepth::UInt16 ? "_16" : "_float");
    });

TEST(IOImage, IntegerDepthsRoundToNearest) {
  mtfn::test::TempDir dir;
  const cv::Mat img = pattern(4, 2, [](int u, int v) { return u * 10.0f + (v ? 0.6f : 0.4f) - 0.5f * (u == 0); });
  const std::string path = dir.file("r.png");
  mtfn::writeImage(img, path, ImageDepth::UInt8);
  const cv::Mat back = mtfn::readImage(path);
  for (int v = 0; v < 2; ++v)
    for (int u = 0; u < 4; ++u) EXPECT_EQ(back.at<float>(v, u), std::nearbyint(img.at<float>(v, u))) << u << "," << v;
}

TEST(IOImage, RoiOfALargerImageIsWrittenRowByRow) {
  mtfn::test::TempDir dir;
  const cv::Mat big = pattern(50, 40, [](int u, int v) { return static_cast<float>(u + 100 * v); });
  const cv::Mat roi = big(cv::Rect(5, 7, W, H));
  for (const char* f : {"roi.mha", "roi.png"}) {
    mtfn::writeImage(roi, dir.file(f), std::string(f) == "roi.png" ? ImageDepth::UInt16 : ImageDepth::Float32);
    expectBitExact(mtfn::readImage(dir.file(f)), roi.clone());
  }
}

TEST(IOImage, SingleSliceVolumeReadsAsImage) {
  mtfn::test::TempDir dir;
  mtfn::VolumeF v({W, H, 1}, mtfn::Vec3(1, 1, 1), mtfn::Vec3(0, 0, 0));
  for (size_t i = 0; i < v.voxels.size(); ++i) v.voxels[i] = static_cast<float>(i) * 0.5f;
  mtfn::writeVolume(v, dir.file("slice.mha"));
  const cv::Mat m = mtfn::readImage(dir.file("slice.mha"));
  ASSERT_EQ(m.cols, W);
  EXPECT_EQ(m.at<float>(2, 3), v.at(3, 2, 0));
}

// ------------------------------------------------------------------ malformed input

TEST(IOImage, MalformedFilesAreInputErrorsNamingTheFile) {
  mtfn::test::TempDir dir;
  const auto read = [](const std::string& p) { return [p] { mtfn::readImage(p); }; };
  expectInputError(read(dir.file("absent.png")), dir.file("absent.png"), "no such file");
  expectInputError(read(dir.path().string()), dir.path().string(), "folder");
  const std::string jpg = dir.file("x.jpg");
  writeFile(jpg, {1, 2, 3});
  expectInputError(read(jpg), jpg, "unknown file extension");

  Bytes png = makePng(W, H, 0, 8, std::vector<std::uint32_t>(W * H, 9));
  const std::string truncated = dir.file("truncated.png");
  writeFile(truncated, Bytes(png.begin(), png.begin() + 60));
  expectInputError(read(truncated), truncated, "cannot be decoded");
  const std::string garbage = dir.file("garbage.png"), empty = dir.file("empty.tif");
  writeFile(garbage, Bytes(200, 0xAB));
  writeFile(empty, {});
  expectInputError(read(garbage), garbage, "cannot be decoded");
  expectInputError(read(empty), empty, "empty.tif");
  const std::string badMha = dir.file("bad.mha");
  writeFile(badMha, Bytes{'N', 'D', 'i', 'm', 's', ' ', '=', ' ', 'x', '\n'});
  expectInputError(read(badMha), badMha, "bad.mha");

  // A 3D volume is not a 2D image.
  mtfn::VolumeF v({4, 3, 2}, mtfn::Vec3(1, 1, 1), mtfn::Vec3(0, 0, 0));
  mtfn::writeVolume(v, dir.file("vol.mha"));
  expectInputError(read(dir.file("vol.mha")), dir.file("vol.mha"), "3D image (4x3x2)");
  // A vector MetaImage.
  const std::string vec = dir.file("vec.mha");
  {
    std::ofstream o(vec, std::ios::binary);
    o << "ObjectType = Image\nNDims = 2\nBinaryData = True\nDimSize = 2 2\nElementNumberOfChannels = 3\n"
         "ElementType = MET_UCHAR\nElementDataFile = LOCAL\n";
    o << std::string(12, '\0');
  }
  expectInputError(read(vec), vec, "components");
}

TEST(IOImage, InvalidWritesAreInputErrorsAndLeaveNoFile) {
  mtfn::test::TempDir dir;
  const cv::Mat ok = pattern(W, H, [](int u, int v) { return static_cast<float>(u + v); });
  const std::string png = dir.file("o.png");
  cv::Mat over = ok.clone();
  over.at<float>(1, 3) = 256.0f;
  expectInputError([&] { mtfn::writeImage(over, png, ImageDepth::UInt8); }, png, "pixel (u 3, v 1) = 256");
  cv::Mat neg = ok.clone();
  neg.at<float>(2, 0) = -0.6f;
  expectInputError([&] { mtfn::writeImage(neg, dir.file("o.tif"), ImageDepth::UInt16); }, dir.file("o.tif"),
                   "pixel (u 0, v 2)");
  cv::Mat nan = ok.clone();
  nan.at<float>(0, 0) = std::nanf("");
  expectInputError([&] { mtfn::writeImage(nan, dir.file("o.mha"), ImageDepth::UInt8); }, dir.file("o.mha"),
                   "outside [0, 255]");
  cv::Mat big16 = ok.clone();
  big16.at<float>(0, 1) = 65535.6f;
  expectInputError([&] { mtfn::writeImage(big16, png, ImageDepth::UInt16); }, png, "outside [0, 65535]");
  expectInputError([&] { mtfn::writeImage(ok, png); }, png, "PNG stores 8- or 16-bit");
  expectInputError([&] { mtfn::writeImage(cv::Mat(H, W, CV_8U, cv::Scalar(1)), png, ImageDepth::UInt8); }, png,
                   "CV_32F");
  expectInputError([&] { mtfn::writeImage(cv::Mat(), png, ImageDepth::UInt8); }, png, "CV_32F");
  expectInputError([&] { mtfn::writeImage(ok, dir.file("o.bmp")); }, dir.file("o.bmp"), "unknown file extension");
  expectInputError([&] { mtfn::writeImage(ok, dir.file("none/o.mha")); }, dir.file("none/o.mha"),
                   "folder does not exist");
  EXPECT_TRUE(fs::is_empty(dir.path())) << "a refused write left a file";
}

} // namespace
