// Volume I/O (Logic/IO/VolumeIO.h). Oracles: round trips with exact or stated
// tolerances; hand-written NRRD, MetaImage and NIfTI headers whose voxel positions are
// computed here from each format's definition (what ITK's TransformIndexToPhysicalPoint
// gives for them); the real CTs' header and voxel values as read by an independent
// parser (Python/numpy on the decompressed NIfTI, recorded below); a DICOM series whose
// slice files are renamed out of order before reading.
#include "TestSupport.h"

#include "Core/Error.h"
#include "IO/VolumeIO.h"

#include <Eigen/Geometry>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>

namespace fs = std::filesystem;
using mtfn::InputError;
using mtfn::Mat3;
using mtfn::Vec3;
using mtfn::VolumeF;
using mtfn::VoxelType;

namespace {

/// A real rotation (about a skew axis), not a permutation.
Mat3 skewRotation() { return Eigen::AngleAxisd(0.4, Vec3(1, 2, 3).normalized()).toRotationMatrix(); }

/// Non-isotropic spacing, non-zero origin, rotated axes; values integral HU when
/// `integral`, else floats with fractional parts and a wide dynamic range.
VolumeF testVolume(bool integral, const Mat3& direction = skewRotation()) {
  VolumeF v({7, 5, 4}, Vec3(0.7, 1.25, 2.5), Vec3(-120.375, 33.3, 1007.125), direction);
  for (int k = 0; k < v.size[2]; ++k)
    for (int j = 0; j < v.size[1]; ++j)
      for (int i = 0; i < v.size[0]; ++i) {
        const int n = static_cast<int>(v.offset(i, j, k));
        v.at(i, j, k) = integral ? static_cast<float>((n * 389) % 4096 - 1024)
                                 : static_cast<float>(std::sin(0.37 * n) * std::pow(10.0, n % 7 - 3));
      }
  return v;
}

void expectNear(const Vec3& a, const Vec3& b, double relTol, const char* what) {
  for (int r = 0; r < 3; ++r)
    EXPECT_LE(std::abs(a[r] - b[r]), relTol * std::max(1.0, std::abs(b[r])))
        << what << "[" << r << "]: " << a[r] << " vs " << b[r];
}

void expectGeometry(const VolumeF& got, const VolumeF& want, double relTol) {
  EXPECT_EQ(got.size, want.size);
  expectNear(got.spacing, want.spacing, relTol, "spacing");
  expectNear(got.origin, want.origin, relTol, "origin");
  for (int c = 0; c < 3; ++c) expectNear(got.direction.col(c), want.direction.col(c), relTol, "direction column");
}

void expectBitExact(const VolumeF& got, const VolumeF& want) {
  ASSERT_EQ(got.voxels.size(), want.voxels.size());
  EXPECT_EQ(0, std::memcmp(got.voxels.data(), want.voxels.data(), want.voxels.size() * sizeof(float)))
      << "voxel values differ";
}

void writeBytes(const std::string& path, const std::string& header, const void* data, size_t bytes) {
  std::ofstream out(path, std::ios::binary);
  out << header;
  out.write(static_cast<const char*>(data), static_cast<std::streamsize>(bytes));
}

std::string num(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

/// Files in a folder, to check that no temporary file is left behind.
std::set<std::string> listing(const fs::path& folder) {
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(folder)) names.insert(e.path().filename().string());
  return names;
}

using mtfn::test::expectInputError;

// ------------------------------------------------------------------ round trips

struct RoundTrip {
  const char* extension;
  VoxelType onDisk;
  bool compress;
  double geometryTol; // relative
};

std::string name(const testing::TestParamInfo<RoundTrip>& p) {
  std::string ext = p.param.extension + 1;
  for (char& c : ext)
    if (c == '.') c = '_';
  return ext + (p.param.onDisk == VoxelType::Int16 ? "_Int16" : "_Float32") + (p.param.compress ? "_z" : "_raw");
}

class IOVolumeRoundTrip : public testing::TestWithParam<RoundTrip> {};

TEST_P(IOVolumeRoundTrip, ValuesBitExactGeometryWithinTolerance) {
  const RoundTrip& p = GetParam();
  mtfn::test::TempDir dir;
  const VolumeF v = testVolume(p.onDisk == VoxelType::Int16);
  const std::string path = dir.file(std::string("ct") + p.extension);
  mtfn::writeVolume(v, path, p.onDisk, p.compress);
  const VolumeF back = mtfn::readVolume(path);
  expectGeometry(back, v, p.geometryTol);
  expectBitExact(back, v);
  // A voxel's position, the quantity every algorithm relies on.
  const Vec3 idx(6, 4, 3);
  expectNear(back.physicalPoint(idx), v.physicalPoint(idx), p.geometryTol * 10, "corner voxel");
  // No temporary file or folder is left beside the result.
  for (const auto& f : listing(dir.path())) EXPECT_EQ(f.find(".tmp"), std::string::npos) << f;
}

// NRRD and MetaImage store doubles as text: "exact" = to double rounding (1e-12).
// NIfTI stores float32 geometry: 1e-6 relative.
INSTANTIATE_TEST_SUITE_P(Formats, IOVolumeRoundTrip,
                         testing::Values(RoundTrip{".nrrd", VoxelType::Int16, true, 1e-12},
                                         RoundTrip{".nrrd", VoxelType::Float32, true, 1e-12},
                                         RoundTrip{".nrrd", VoxelType::Float32, false, 1e-12},
                                         RoundTrip{".nhdr", VoxelType::Int16, true, 1e-12},
                                         RoundTrip{".mha", VoxelType::Int16, true, 1e-12},
                                         RoundTrip{".mha", VoxelType::Float32, false, 1e-12},
                                         RoundTrip{".mhd", VoxelType::Float32, true, 1e-12},
                                         RoundTrip{".nii.gz", VoxelType::Int16, true, 1e-6},
                                         RoundTrip{".nii.gz", VoxelType::Float32, true, 1e-6},
                                         RoundTrip{".nii", VoxelType::Float32, false, 1e-6}),
                         name);

TEST(IOVolume, DetachedHeaderWritesDataFileBesideIt) {
  mtfn::test::TempDir dir;
  const VolumeF v = testVolume(true);
  mtfn::writeVolume(v, dir.file("a.mhd"), VoxelType::Int16, false);
  mtfn::writeVolume(v, dir.file("b.nhdr"), VoxelType::Int16, true);
  const auto files = listing(dir.path());
  EXPECT_EQ(files.size(), 4u) << "header + data file each";
  EXPECT_TRUE(files.count("a.mhd") && files.count("b.nhdr"));
  // Overwriting keeps a readable pair.
  mtfn::writeVolume(v, dir.file("a.mhd"), VoxelType::Int16, false);
  expectBitExact(mtfn::readVolume(dir.file("a.mhd")), v);
  EXPECT_EQ(listing(dir.path()).size(), 4u);
}

TEST(IOVolume, LeftHandedDirectionRoundTrips) {
  mtfn::test::TempDir dir;
  Mat3 d = skewRotation();
  d.col(2) = -d.col(2);
  const VolumeF v = testVolume(true, d);
  for (const char* ext : {".nrrd", ".mha", ".nii.gz"}) {
    const std::string path = dir.file(std::string("lh") + ext);
    mtfn::writeVolume(v, path, VoxelType::Int16);
    const VolumeF back = mtfn::readVolume(path);
    expectGeometry(back, v, 1e-6);
    expectBitExact(back, v);
  }
}

// ------------------------------------------------ positions from hand-written files

struct Geometry {
  Vec3 origin;
  Mat3 axes; // columns: the physical step of one index along i, j, k (direction * spacing)
};

Geometry handGeometry() {
  const Vec3 spacing(0.6, 0.9, 2.0);
  return {Vec3(12.5, -250.25, 80.0), skewRotation() * spacing.asDiagonal()};
}

std::vector<std::int16_t> rampValues(int n) {
  std::vector<std::int16_t> v(n);
  for (int i = 0; i < n; ++i) v[i] = static_cast<std::int16_t>(i * 7 - 100);
  return v;
}

void expectPositions(const VolumeF& v, const Geometry& g, const Mat3& toLps, double tol) {
  for (const Vec3& idx : {Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(0, 3, 0), Vec3(0, 0, 4), Vec3(2, 3, 4), Vec3(1, 2, 3)}) {
    const Vec3 want = toLps * (g.origin + g.axes * idx);
    const Vec3 got = v.physicalPoint(idx);
    EXPECT_LE((got - want).norm(), tol) << "index " << idx.transpose() << ": " << got.transpose() << " vs "
                                        << want.transpose();
  }
}

TEST(IOVolume, NrrdSpaceDirectionsGivePhysicalPositions) {
  mtfn::test::TempDir dir;
  const Geometry g = handGeometry();
  const auto values = rampValues(3 * 4 * 5);
  for (const bool ras : {false, true}) {
    std::ostringstream h;
    h << "NRRD0004\ntype: short\ndimension: 3\nspace: " << (ras ? "right-anterior-superior" : "left-posterior-superior")
      << "\nsizes: 3 4 5\nspace directions:";
    for (int c = 0; c < 3; ++c)
      h << " (" << num(g.axes(0, c)) << "," << num(g.axes(1, c)) << "," << num(g.axes(2, c)) << ")";
    h << "\nkinds: domain domain domain\nendian: little\nencoding: raw\nspace origin: (" << num(g.origin[0]) << ","
      << num(g.origin[1]) << "," << num(g.origin[2]) << ")\n\n";
    const std::string path = dir.file(ras ? "ras.nrrd" : "lps.nrrd");
    writeBytes(path, h.str(), values.data(), values.size() * 2);
    const VolumeF v = mtfn::readVolume(path);
    ASSERT_EQ(v.size, (std::array<int, 3>{3, 4, 5}));
    // ITK works in LPS: a RAS file's coordinates come back with x and y negated.
    const Mat3 toLps = ras ? Vec3(-1, -1, 1).asDiagonal().toDenseMatrix() : Mat3::Identity();
    expectPositions(v, g, toLps, 1e-9);
    EXPECT_EQ(v.at(2, 3, 4), values[v.offset(2, 3, 4)]);
    EXPECT_EQ(v.at(1, 0, 0), -93.0f);
  }
}

TEST(IOVolume, MetaImageTransformMatrixGivesPhysicalPositions) {
  mtfn::test::TempDir dir;
  const Geometry g = handGeometry();
  const Vec3 spacing(0.6, 0.9, 2.0);
  const Mat3 d = skewRotation();
  const auto values = rampValues(3 * 4 * 5);
  std::ostringstream h;
  // MetaIO's TransformMatrix lists the direction of axis i, then j, then k.
  h << "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\nCompressedData = False\n"
    << "TransformMatrix =";
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) h << " " << num(d(r, c));
  h << "\nOffset = " << num(g.origin[0]) << " " << num(g.origin[1]) << " " << num(g.origin[2])
    << "\nElementSpacing = " << num(spacing[0]) << " " << num(spacing[1]) << " " << num(spacing[2])
    << "\nDimSize = 3 4 5\nElementType = MET_SHORT\nElementDataFile = LOCAL\n";
  const std::string path = dir.file("hand.mha");
  writeBytes(path, h.str(), values.data(), values.size() * 2);
  const VolumeF v = mtfn::readVolume(path);
  expectPositions(v, g, Mat3::Identity(), 1e-9);
  EXPECT_EQ(v.at(2, 3, 4), values[v.offset(2, 3, 4)]);
}

/// A minimal NIfTI-1 single file (.nii): int16, sform only (qform_code 0), in RAS.
std::string niftiHeader(const std::array<int, 3>& n, const Vec3& spacing, const Eigen::Matrix<float, 3, 4>& sform) {
  std::string h(352, '\0');
  auto put = [&h](size_t at, const auto& value) { std::memcpy(&h[at], &value, sizeof value); };
  put(0, std::int32_t(348));
  const std::int16_t dim[8] = {3, std::int16_t(n[0]), std::int16_t(n[1]), std::int16_t(n[2]), 1, 1, 1, 1};
  put(40, dim);
  put(70, std::int16_t(4));  // datatype int16
  put(72, std::int16_t(16)); // bitpix
  const float pixdim[8] = {1, float(spacing[0]), float(spacing[1]), float(spacing[2]), 1, 1, 1, 1};
  put(76, pixdim);
  put(108, 352.0f);          // vox_offset
  put(112, 1.0f);            // scl_slope
  put(123, char(2));         // xyzt_units: mm
  put(252, std::int16_t(0)); // qform_code
  put(254, std::int16_t(1)); // sform_code: scanner
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) put(280 + (r * 4 + c) * 4, sform(r, c));
  std::memcpy(&h[344], "n+1", 4);
  return h;
}

TEST(IOVolume, NiftiSformGivesLpsPositions) {
  mtfn::test::TempDir dir;
  const Vec3 spacing(0.6, 0.9, 2.0);
  const Geometry g = handGeometry();
  Eigen::Matrix<float, 3, 4> sform;
  sform.leftCols<3>() = g.axes.cast<float>();
  sform.col(3) = g.origin.cast<float>();
  const auto values = rampValues(3 * 4 * 5);
  const std::string path = dir.file("hand.nii");
  writeBytes(path, niftiHeader({3, 4, 5}, spacing, sform), values.data(), values.size() * 2);
  const VolumeF v = mtfn::readVolume(path);
  // The oracle from the float32 header entries: NIfTI's sform is in RAS, ITK's space LPS.
  const Geometry stored{sform.col(3).cast<double>(), sform.leftCols<3>().cast<double>()};
  expectPositions(v, stored, Vec3(-1, -1, 1).asDiagonal().toDenseMatrix(), 1e-4);
  EXPECT_EQ(v.at(2, 3, 4), values[v.offset(2, 3, 4)]);
}

// ------------------------------------------------------------------ real CTs

struct RealCt {
  const char* file;
  int slices;
  float minHu, maxHu;
  double sum;
  struct Sample {
    int i, j, k;
    float hu;
  } samples[5];
};

// Reference values from an independent reader (numpy on the gunzipped NIfTI): header
// sform_code 2 with srow = diag(3, 3, 3) and offset (-177.95632934570312,
// 11.319000244140625, 94.3017578125) in RAS; the voxel sum, extremes and samples.
const RealCt kRealCts[] = {
    {"ct/totalseg_example_ct.nii.gz",
     112,
     -1207,
     3382,
     -496851173.0,
     {{0, 0, 0, -1023}, {61, 50, 56, 164}, {121, 100, 111, -997}, {30, 70, 5, -73}, {100, 20, 109, -110}}},
    {"ct/totalseg_example_ct_sm.nii.gz",
     30,
     -1100,
     1207,
     -130894872.0,
     {{0, 0, 0, -1024}, {61, 50, 15, 0}, {121, 100, 29, -997}, {30, 70, 5, -44}, {100, 20, 27, -110}}},
};

void checkRealCt(const RealCt& ref, const std::string& path) {
  const VolumeF v = mtfn::readVolume(path);
  ASSERT_EQ(v.size, (std::array<int, 3>{122, 101, ref.slices}));
  expectNear(v.spacing, Vec3(3, 3, 3), 1e-9, "spacing");
  EXPECT_LE((v.direction.transpose() * v.direction - Mat3::Identity()).cwiseAbs().maxCoeff(), 1e-9)
      << "direction not orthonormal";
  // RAS-aligned file -> LPS: the i and j axes point to -x and -y, the origin's x, y flip.
  EXPECT_LE((v.direction - Vec3(-1, -1, 1).asDiagonal().toDenseMatrix()).cwiseAbs().maxCoeff(), 1e-6);
  expectNear(v.origin, Vec3(177.95632934570312, -11.319000244140625, 94.3017578125), 1e-7, "origin");
  float lo = v.voxels[0], hi = v.voxels[0];
  double sum = 0;
  for (const float x : v.voxels) {
    lo = std::min(lo, x);
    hi = std::max(hi, x);
    sum += x;
  }
  EXPECT_EQ(lo, ref.minHu);
  EXPECT_EQ(hi, ref.maxHu);
  EXPECT_EQ(sum, ref.sum);
  for (const auto& s : ref.samples) EXPECT_EQ(v.at(s.i, s.j, s.k), s.hu) << s.i << "," << s.j << "," << s.k;

  mtfn::test::TempDir dir;
  for (const VoxelType t : {VoxelType::Int16, VoxelType::Float32}) {
    mtfn::writeVolume(v, dir.file("ct.nrrd"), t);
    const VolumeF back = mtfn::readVolume(dir.file("ct.nrrd"));
    expectGeometry(back, v, 1e-12);
    expectBitExact(back, v);
  }
}

TEST(IOVolume, RealCtTotalSegmentator) {
  MTFN_REQUIRE_SHARED(path, kRealCts[0].file);
  checkRealCt(kRealCts[0], path);
}

TEST(IOVolume, RealCtTotalSegmentatorSmall) {
  MTFN_REQUIRE_SHARED(path, kRealCts[1].file);
  checkRealCt(kRealCts[1], path);
}

// ------------------------------------------------------------------ DICOM series

TEST(IOVolume, DicomSeriesRoundTripWithShuffledFileNames) {
  mtfn::test::TempDir dir;
  const VolumeF v = testVolume(true);
  const std::string folder = dir.file("series");
  mtfn::writeDicomSeries(v, folder);
  ASSERT_EQ(listing(folder).size(), static_cast<size_t>(v.size[2]));
  EXPECT_EQ(listing(dir.path()).size(), 1u) << "no temporary folder left";
  // Name order opposite to position order: the reader must sort by position.
  const int n = v.size[2];
  for (int k = 0; k < n; ++k) {
    char from[32], to[32];
    std::snprintf(from, sizeof from, "slice%04d.dcm", k);
    std::snprintf(to, sizeof to, "img_%c.dcm", 'z' - k);
    fs::rename(fs::path(folder) / from, fs::path(folder) / to);
  }
  const VolumeF back = mtfn::readVolume(folder);
  EXPECT_EQ(back.size, v.size);
  expectNear(back.spacing, v.spacing, 1e-6, "spacing");
  EXPECT_LE((back.origin - v.origin).norm(), 1e-4);
  EXPECT_LE((back.direction - v.direction).cwiseAbs().maxCoeff(), 1e-6);
  for (const Vec3& idx : {Vec3(0, 0, 0), Vec3(6, 4, 3), Vec3(3, 0, 2)})
    EXPECT_LE((back.physicalPoint(idx) - v.physicalPoint(idx)).norm(), 1e-4) << idx.transpose();
  expectBitExact(back, v);
}

TEST(IOVolume, DicomSeriesLeftHandedKeepsVoxelPositions) {
  mtfn::test::TempDir dir;
  Mat3 d = skewRotation();
  d.col(2) = -d.col(2);
  const VolumeF v = testVolume(true, d);
  mtfn::writeDicomSeries(v, dir.file("lh/"));
  const VolumeF back = mtfn::readVolume(dir.file("lh"));
  ASSERT_EQ(back.size, v.size);
  EXPECT_GT(back.direction.determinant(), 0);
  // Same voxel, same place: (i, j, k) of the input is (i, j, n-1-k) of the series.
  for (const auto& ijk : {std::array<int, 3>{0, 0, 0}, {6, 4, 3}, {2, 1, 1}}) {
    const int kb = v.size[2] - 1 - ijk[2];
    EXPECT_EQ(back.at(ijk[0], ijk[1], kb), v.at(ijk[0], ijk[1], ijk[2]));
    EXPECT_LE((back.physicalPoint(Vec3(ijk[0], ijk[1], kb)) - v.physicalPoint(Vec3(ijk[0], ijk[1], ijk[2]))).norm(),
              1e-4);
  }
}

TEST(IOVolume, DicomSeriesMalformedFoldersAreInputErrors) {
  mtfn::test::TempDir dir;
  const VolumeF v = testVolume(true);
  // A missing middle slice: uneven spacing.
  const std::string gap = dir.file("gap");
  mtfn::writeDicomSeries(v, gap);
  fs::remove(fs::path(gap) / "slice0001.dcm");
  expectInputError([&] { mtfn::readVolume(gap); }, gap, "not evenly spaced");
  // A folder without DICOM files.
  const std::string empty = dir.file("empty");
  fs::create_directory(empty);
  writeBytes(empty + "/notes.txt", "hello", "", 0);
  expectInputError([&] { mtfn::readVolume(empty); }, empty, "no DICOM");
  // Two series in one folder.
  const std::string two = dir.file("two"), other = dir.file("other");
  mtfn::writeDicomSeries(v, two);
  mtfn::writeDicomSeries(v, other);
  for (const auto& f : listing(other)) fs::rename(fs::path(other) / f, fs::path(two) / ("b_" + f));
  expectInputError([&] { mtfn::readVolume(two); }, two, "2 DICOM series");
  // Writing refuses a non-empty folder and fractional HU.
  expectInputError([&] { mtfn::writeDicomSeries(v, two); }, two, "not an empty folder");
  VolumeF frac = v;
  frac.at(1, 1, 1) = 0.5f;
  expectInputError([&] { mtfn::writeDicomSeries(frac, dir.file("frac")); }, dir.file("frac"), "not an integer");
  EXPECT_FALSE(fs::exists(dir.file("frac")));
}

// ------------------------------------------------------------------ malformed input

/// A MetaImage header with raw int16 data of the declared size (when it has one).
std::string metaFile(const mtfn::test::TempDir& dir, const std::string& name, const std::string& fields,
                     size_t dataBytes) {
  const std::string path = dir.file(name);
  const std::string header = "ObjectType = Image\n" + fields + "ElementType = MET_SHORT\nElementDataFile = LOCAL\n";
  const std::vector<char> data(dataBytes, 0);
  writeBytes(path, header, data.data(), data.size());
  return path;
}

TEST(IOVolume, MalformedFilesAreInputErrorsNamingTheFile) {
  mtfn::test::TempDir dir;
  const auto read = [](const std::string& p) { return [p] { mtfn::readVolume(p); }; };

  expectInputError(read(dir.file("absent.nrrd")), dir.file("absent.nrrd"), "no such file");
  const std::string unknown = dir.file("ct.xyz");
  writeBytes(unknown, "data", "", 0);
  expectInputError(read(unknown), unknown, "unknown file extension");

  const std::string base = "NDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n";
  expectInputError(read(metaFile(dir, "zero_spacing.mha", base + "ElementSpacing = 0 1 1\nDimSize = 2 2 2\n", 16)),
                   dir.file("zero_spacing.mha"), "spacing");
  expectInputError(read(metaFile(dir, "no_voxels.mha", base + "DimSize = 0 4 4\n", 0)), dir.file("no_voxels.mha"),
                   "no voxels");
  expectInputError(
      read(metaFile(dir, "shear.mha", base + "TransformMatrix = 1 0 0 0.5 1 0 0 0 1\nDimSize = 2 2 2\n", 16)),
      dir.file("shear.mha"), "not orthonormal");
  expectInputError(
      read(metaFile(dir, "fourd.mha",
                    "NDims = 4\nBinaryData = True\nBinaryDataByteOrderMSB = False\nDimSize = 2 2 2 2\n", 32)),
      dir.file("fourd.mha"), "4D");
  expectInputError(read(metaFile(dir, "vector.mha", base + "DimSize = 2 2 2\nElementNumberOfChannels = 3\n", 48)),
                   dir.file("vector.mha"), "components");
  expectInputError(read(metaFile(dir, "truncated.mha", base + "DimSize = 20 20 20\n", 100)), dir.file("truncated.mha"),
                   "incomplete");
  expectInputError(read(metaFile(dir, "flat.mha",
                                 "NDims = 2\nBinaryData = True\nBinaryDataByteOrderMSB = False\nDimSize = 4 4\n", 32)),
                   dir.file("flat.mha"), "2D");
  const std::string garbageMha = dir.file("garbage.mha");
  writeBytes(garbageMha, "NDims = banana\nDimSize = x y z\n", "", 0);
  expectInputError(read(garbageMha), garbageMha, "header cannot be parsed");

  // NRRD: a corrupt header, zero and non-orthogonal space directions.
  const std::string badType = dir.file("bad_type.nrrd");
  writeBytes(badType, "NRRD0004\ntype: banana\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n\n", "", 0);
  expectInputError(read(badType), badType, "couldn't parse type");
  const std::vector<std::int16_t> eight(8, 1);
  const std::string nrrdHead =
      "NRRD0004\ntype: short\ndimension: 3\nspace: left-posterior-superior\nsizes: 2 2 2\n"
      "endian: little\nencoding: raw\nspace origin: (0,0,0)\n";
  const std::string zeroNrrd = dir.file("zero.nrrd");
  writeBytes(zeroNrrd, nrrdHead + "spacings: 0 1 1\n\n", eight.data(), 16);
  expectInputError(read(zeroNrrd), zeroNrrd, "spacing (0) invalid"); // refused by the NRRD parser itself
  const std::string zeroAxis = dir.file("zero_axis.nrrd");
  writeBytes(zeroAxis, nrrdHead + "space directions: (0,0,0) (0,1,0) (0,0,1)\n\n", eight.data(), 16);
  expectInputError(read(zeroAxis), zeroAxis, "spacing (0 1 1) mm is not positive"); // accepted by ITK, refused here
  const std::string skewNrrd = dir.file("skew.nrrd");
  writeBytes(skewNrrd, nrrdHead + "space directions: (1,0,0) (1,1,0) (0,0,1)\n\n", eight.data(), 16);
  expectInputError(read(skewNrrd), skewNrrd, "not orthonormal");

  // NIfTI: a truncated header and a header whose data is missing.
  const std::string shortNii = dir.file("short.nii");
  writeBytes(shortNii, std::string(100, 'x'), "", 0);
  expectInputError(read(shortNii), shortNii, "not a readable NIfTI file");
  Eigen::Matrix<float, 3, 4> sform = Eigen::Matrix<float, 3, 4>::Zero();
  sform.leftCols<3>() = Eigen::Matrix3f::Identity();
  const std::string noData = dir.file("nodata.nii");
  writeBytes(noData, niftiHeader({10, 10, 10}, Vec3(1, 1, 1), sform), "", 0);
  expectInputError(read(noData), noData, "incomplete");
  const std::string gz = dir.file("broken.nii.gz");
  writeBytes(gz, "\x1f\x8b\x08 this is not a gzip stream", "", 0);
  expectInputError(read(gz), gz, "not a readable NIfTI file");
}

// MetaIO and NIfTI report a short data read only on the console (or not at all) and
// zero-fill; every format must refuse a file cut in half instead.
TEST(IOVolume, TruncatedDataIsAnInputError) {
  mtfn::test::TempDir dir;
  VolumeF v({40, 30, 20}, Vec3(1, 1, 1), Vec3(0, 0, 0));
  for (size_t i = 0; i < v.voxels.size(); ++i) v.voxels[i] = static_cast<float>(i % 1000) - 500.0f;
  struct Case {
    const char* header;
    const char* data;
    bool compress;
  };
  for (const Case c :
       {Case{"a.mha", "a.mha", false}, Case{"b.mha", "b.mha", true}, Case{"c.mhd", "c.raw", false},
        Case{"d.mhd", "d.zraw", true}, Case{"e.nii", "e.nii", false}, Case{"f.nii.gz", "f.nii.gz", true},
        Case{"g.nrrd", "g.nrrd", false}, Case{"h.nrrd", "h.nrrd", true}, Case{"i.nhdr", "i.raw.gz", true}}) {
    const std::string header = dir.file(c.header), data = dir.file(c.data);
    mtfn::writeVolume(v, header, VoxelType::Int16, c.compress);
    ASSERT_TRUE(fs::exists(data)) << data;
    fs::resize_file(data, fs::file_size(data) / 2);
    expectInputError(
        [&] { mtfn::readVolume(header); }, header,
        c.data[0] == 'g' || c.data[0] == 'h' || c.data[0] == 'i' ? std::string(c.header) : std::string("incomplete"));
  }
}

// The truncation check must not refuse a complete file whose last voxel happens to be
// the fill pattern of the first read (0xA5A5 = -23131 as int16) or zero (NIfTI).
TEST(IOVolume, CompleteFilesEndingInPatternOrZeroAreRead) {
  mtfn::test::TempDir dir;
  VolumeF v = testVolume(true);
  for (const float last : {-23131.0f, 0.0f}) {
    v.voxels.back() = last;
    for (const char* f : {"p.mha", "p.mhd", "p.nii", "p.nii.gz", "p.nrrd"}) {
      mtfn::writeVolume(v, dir.file(f), VoxelType::Int16, true);
      expectBitExact(mtfn::readVolume(dir.file(f)), v);
    }
  }
}

TEST(IOVolume, InvalidWritesAreInputErrorsAndLeaveNoFile) {
  mtfn::test::TempDir dir;
  VolumeF v = testVolume(true);
  const std::string path = dir.file("out.nrrd");

  VolumeF frac = v;
  frac.at(3, 2, 1) = 10.25f;
  expectInputError([&] { mtfn::writeVolume(frac, path, VoxelType::Int16); }, path, "voxel (3, 2, 1) = 10.25");
  VolumeF big = v;
  big.at(0, 0, 0) = 40000.0f;
  expectInputError([&] { mtfn::writeVolume(big, path, VoxelType::Int16); }, path, "not an integer within");
  VolumeF nan = v;
  nan.at(0, 1, 0) = std::nanf("");
  expectInputError([&] { mtfn::writeVolume(nan, path, VoxelType::Int16); }, path, "voxel (0, 1, 0)");
  VolumeF flat = v;
  flat.spacing[1] = 0;
  expectInputError([&] { mtfn::writeVolume(flat, path); }, path, "spacing");
  VolumeF sheared = v;
  sheared.direction(0, 1) += 0.1;
  expectInputError([&] { mtfn::writeVolume(sheared, path); }, path, "not orthonormal");
  expectInputError([&] { mtfn::writeVolume(v, dir.file("out.vtk")); }, dir.file("out.vtk"), "unknown file extension");
  const std::string nowhere = dir.file("missing/out.nrrd");
  expectInputError([&] { mtfn::writeVolume(v, nowhere); }, nowhere, "folder does not exist");
  EXPECT_TRUE(listing(dir.path()).empty()) << "a refused write left a file";

  // Float32 keeps what Int16 refuses.
  mtfn::writeVolume(frac, path, VoxelType::Float32);
  expectBitExact(mtfn::readVolume(path), frac);
}

} // namespace
