#include "IO/CaseFolder.h"

#include "Case/FluoroDomain.h"
#include "Core/Error.h"
#include "IO/CaseIO.h"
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
    throw InputError(folder + ": no CT (expected ct.nrrd, ct.mha, ct.nii.gz or a ct/ DICOM folder; a broken "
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

} // namespace mtfn
