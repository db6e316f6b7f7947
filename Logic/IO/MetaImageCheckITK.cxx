// Sanity of a MetaImage header and completeness of its data, checked before ITK reads it
// (ITKSupport.h, metaImageProblem): MetaIO loops for ever on a negative NDims, and a data
// block cut short or corrupt reads without an error (a console message only), partly as
// garbage when the zlib stream is cut. Uses ITK's zlib, as NiftiLengthITK.cxx does. The header is text, "Key = value" lines up to ElementDataFile.
#include "IO/ITKSupport.h"

#include <itk_zlib.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <vector>

namespace mtfn::itkbridge {
namespace {

namespace fs = std::filesystem;

std::string trimmed(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  const auto b = s.find_last_not_of(" \t\r");
  return s.substr(a, b - a + 1);
}

/// Bytes per element of a MetaImage ElementType, 0 when unknown (left to MetaIO).
int elementBytes(const std::string& type) {
  static const std::map<std::string, int> bytes{{"MET_CHAR", 1},       {"MET_UCHAR", 1}, {"MET_SHORT", 2},
                                                {"MET_USHORT", 2},     {"MET_INT", 4},   {"MET_UINT", 4},
                                                {"MET_LONG", 4},       {"MET_ULONG", 4}, {"MET_LONG_LONG", 8},
                                                {"MET_ULONG_LONG", 8}, {"MET_FLOAT", 4}, {"MET_DOUBLE", 8}};
  const auto it = bytes.find(type);
  return it == bytes.end() ? 0 : it->second;
}

/// Why `size` bytes of zlib data at `offset` of `file` do not inflate to `raw` bytes, or "".
std::string inflatedProblem(const std::string& file, uint64_t offset, uint64_t size, double raw) {
  std::ifstream in(file, std::ios::binary);
  in.seekg(static_cast<std::streamoff>(offset));
  z_stream z{};
  if (inflateInit(&z) != Z_OK) return "";
  std::vector<unsigned char> src(1 << 16), dst(1 << 18);
  double out = 0;
  int rc = Z_OK;
  uint64_t left = size;
  while (rc == Z_OK && left > 0) {
    const size_t n = static_cast<size_t>(std::min<uint64_t>(left, src.size()));
    in.read(reinterpret_cast<char*>(src.data()), static_cast<std::streamsize>(n));
    if (static_cast<size_t>(in.gcount()) != n) break;
    left -= n;
    z.next_in = src.data();
    z.avail_in = static_cast<uInt>(n);
    while (rc == Z_OK && z.avail_in > 0) {
      z.next_out = dst.data();
      z.avail_out = static_cast<uInt>(dst.size());
      rc = inflate(&z, Z_NO_FLUSH);
      out += static_cast<double>(dst.size() - z.avail_out);
    }
  }
  const std::string why = z.msg ? z.msg : "error";
  inflateEnd(&z);
  std::ostringstream s;
  s.precision(15);
  if (rc != Z_STREAM_END && rc != Z_OK) {
    s << "its compressed voxel data is corrupt (zlib: " << why << ")";
    return s.str();
  }
  if (out != raw) {
    s << "its compressed voxel data inflates to " << out << " bytes, not the " << raw << " its header declares";
    return s.str();
  }
  return "";
}

} // namespace

std::string metaImageProblem(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return "";
  std::map<std::string, std::string> fields;
  std::string line;
  uint64_t dataOffset = 0;
  bool sawDataFile = false;
  // A header is a few hundred bytes; a file with no ElementDataFile in its first 1 MiB is
  // not one MetaIO can read either (left to its error).
  while (static_cast<uint64_t>(in.tellg()) < (1u << 20) && std::getline(in, line)) {
    const auto eq = line.find('=');
    if (eq == std::string::npos) continue;
    const std::string key = trimmed(line.substr(0, eq)), value = trimmed(line.substr(eq + 1));
    fields[key] = value;
    if (key == "ElementDataFile") {
      sawDataFile = true;
      dataOffset = static_cast<uint64_t>(in.tellg());
      break;
    }
  }
  if (!sawDataFile) return "";

  long ndims = 0;
  if (fields.count("NDims")) {
    std::istringstream s(fields["NDims"]);
    if (!(s >> ndims) || ndims < 1 || ndims > 16) return "its header's NDims (" + fields["NDims"] + ") is not 1 to 16";
  }
  std::vector<double> dims;
  {
    std::istringstream s(fields["DimSize"]);
    for (double d; s >> d;) {
      if (d < 0 || d != static_cast<double>(static_cast<int64_t>(d)))
        return "its header's DimSize (" + fields["DimSize"] + ") is not a list of whole, non-negative sizes";
      dims.push_back(d);
    }
  }
  if (ndims == 0 || static_cast<long>(dims.size()) != ndims) return "";     // MetaIO refuses it
  if (fields.count("HeaderSize") && fields["HeaderSize"] != "0") return ""; // data elsewhere in the file

  // The data: LOCAL (after the header) or one file beside the header; lists and patterns
  // of slice files are left to MetaIO.
  const std::string dataFile = fields["ElementDataFile"];
  std::string dataPath = path;
  double have = 0;
  std::error_code ec;
  if (dataFile == "LOCAL") {
    have = static_cast<double>(fs::file_size(path, ec)) - static_cast<double>(dataOffset);
  } else if (dataFile.find(' ') == std::string::npos && dataFile.find('%') == std::string::npos && dataFile != "LIST") {
    const fs::path data = fs::path(path).parent_path() / dataFile;
    if (!fs::exists(data, ec)) return "its data file " + data.string() + " does not exist";
    have = static_cast<double>(fs::file_size(data, ec));
    dataPath = data.string();
    dataOffset = 0;
  } else {
    return "";
  }
  if (ec) return "";

  const int bytes = elementBytes(fields["ElementType"]);
  if (bytes == 0) return ""; // MetaIO knows the type, or refuses it
  double channels = 1;
  if (fields.count("ElementNumberOfChannels")) {
    std::istringstream s(fields["ElementNumberOfChannels"]);
    if (!(s >> channels) || channels < 1) return "";
  }
  double raw = channels * bytes;
  for (double d : dims) raw *= d;
  double want = raw;
  const bool compressed = fields["CompressedData"] == "True" || fields["CompressedData"] == "true";
  if (compressed) {
    if (!fields.count("CompressedDataSize")) return "";
    std::istringstream s(fields["CompressedDataSize"]);
    if (!(s >> want) || want <= 0)
      return "its header's CompressedDataSize (" + fields["CompressedDataSize"] + ") is not a size";
    // The stream must also inflate to exactly the voxels: MetaIO hands back whatever a
    // corrupt stream gave before its error.
    if (have >= want) return inflatedProblem(dataPath, dataOffset, static_cast<uint64_t>(want), raw);
  }
  if (have >= want) return "";
  std::ostringstream s;
  s.precision(15);
  s << "its voxel data is incomplete: the header declares " << want << (compressed ? " compressed" : "")
    << " bytes, the file holds " << have << " (truncated file?)";
  return s.str();
}

} // namespace mtfn::itkbridge
