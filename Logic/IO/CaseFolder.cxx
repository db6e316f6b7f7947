#include "IO/CaseFolder.h"

#include "Case/DisplayWindow.h"
#include "Case/FluoroDomain.h"
#include "Core/Error.h"
#include "IO/AtomicFile.h"
#include "IO/CaseIO.h"
#include "IO/FileName.h"
#include "IO/ImageIO.h"

#include <filesystem>

namespace mtfn {

namespace fs = std::filesystem;

std::string findCaseCT(const std::string& folder) {
  for (const char* name : {"ct.nrrd", "ct.nhdr", "ct.mha", "ct.mhd", "ct.nii.gz", "ct.nii"})
    if (fs::exists(fs::path(folder) / name)) return (fs::path(folder) / name).string();
  if (fs::is_directory(fs::path(folder) / "ct")) return (fs::path(folder) / "ct").string();
  return {};
}

EvaluationCase readCase(const std::string& folder) {
  if (!fs::is_directory(folder)) throw InputError(folder + ": not a case folder (no such directory)");
  EvaluationCase c;
  c.folder = folder;
  const fs::path dir(folder);
  c.ctPath = findCaseCT(folder);
  if (c.ctPath.empty())
    throw InputError(folder +
                     ": no CT (expected ct.nrrd, ct.mha, ct.nii.gz or a ct/ DICOM folder; a broken "
                     "symbolic link counts as missing)");
  c.carm = readCArm((dir / "carm.json").string());
  c.frame = readFrame((dir / "frame.json").string());
  c.initPatientToFG = readInitPose((dir / "init.json").string());
  if (fs::exists(dir / "truth.json")) c.truth = readTruth((dir / "truth.json").string());
  if (fs::exists(dir / "targets.csv")) c.targets = readTargets((dir / "targets.csv").string());
  std::string fluoro;
  for (const char* name : {"fluoro.mha", "fluoro.png", "fluoro.tif", "fluoro.tiff", "fluoro.mhd"})
    if (fs::exists(dir / name)) {
      fluoro = (dir / name).string();
      break;
    }
  if (fluoro.empty()) throw InputError(folder + ": no fluoro image (expected fluoro.png, fluoro.tif or fluoro.mha)");
  c.fluoroLineIntegral = toLineIntegral(readImage(fluoro), c.carm, fluoro);
  return c;
}

void linkCaseCT(const std::string& ctPath, const std::string& folder) {
  const fs::path ct = fs::absolute(ctPath), dir(folder);
  std::string name = "ct";
  if (!fs::is_directory(ct)) {
    // The whole .nii.gz, else the last extension only: a stem may have dots of its own
    // (the experiments' phantom2-183x140x399-1.6x1.6x1_ct.nrrd).
    const std::string ext = hasExtension(ct.string(), ".nii.gz") ? ".nii.gz" : ct.extension().string();
    if (ext.empty()) throw InputError(ctPath + ": the CT file has no extension");
    name += ext;
  }
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().rfind("ct.", 0) == 0 || e.path().filename() == "ct") fs::remove(e.path());
  fs::create_symlink(fs::relative(ct, fs::absolute(dir)), dir / name);
}

namespace {

void writeCaseFiles(const std::string& folder, const CaseFolderContent& c) {
  const fs::path dir(folder);
  fs::create_directories(dir);
  linkCaseCT(c.ctPath, folder);
  for (const char* old : {"fluoro.png", "fluoro.mha"}) fs::remove(dir / old);
  if (c.carm.intensity == CArmSpec::Intensity::Display) {
    writeImage(c.fluoro, (dir / "fluoro.png").string(), ImageDepth::UInt16);
  } else {
    writeImage(c.fluoro, (dir / "fluoro.mha").string(), ImageDepth::Float32);
  }
  if (!c.previewLineIntegral.empty()) {
    cv::Mat preview;
    windowForDisplay(c.previewLineIntegral).convertTo(preview, CV_32F);
    writeImage(preview, (dir / "preview.png").string(), ImageDepth::UInt8);
  }
  writeCArm(c.carm, (dir / "carm.json").string());
  writeFrame(c.frame, (dir / "frame.json").string());
  writeInitPose(c.initPatientToFG, (dir / "init.json").string());
  if (c.truth) writeTruth(*c.truth, (dir / "truth.json").string());
  writeTargets(c.targets, (dir / "targets.csv").string());
  for (const auto& [name, r] : c.results) writeResult(r, (dir / ("result_" + name + ".json")).string());
}

} // namespace

void writeCase(const std::string& folder, const CaseFolderContent& c) {
  std::string target = folder;
  while (target.size() > 1 && target.back() == '/') target.pop_back();
  std::error_code ec;
  const bool fresh = !fs::exists(target, ec) || (fs::is_directory(target, ec) && fs::is_empty(target, ec));
  if (!fresh) return writeCaseFiles(target, c); // a case rewritten in place: file by file
  // A new case appears whole or not at all: a folder cut short by a full disk would read as
  // a case without its truth or targets (both optional).
  const fs::path parent = fs::path(target).parent_path();
  if (!parent.empty()) fs::create_directories(parent);
  const std::string scratch = temporarySibling(target);
  try {
    writeCaseFiles(scratch, c);
    fs::rename(scratch, target); // atomic; replaces an empty folder
  } catch (const fs::filesystem_error& e) {
    fs::remove_all(scratch, ec);
    throw InputError("cannot write case " + target + ": " + e.code().message());
  } catch (const InputError& e) {
    fs::remove_all(scratch, ec);
    throw InputError("cannot write case " + target + ": " + e.what());
  } catch (...) {
    fs::remove_all(scratch, ec);
    throw;
  }
}

} // namespace mtfn
