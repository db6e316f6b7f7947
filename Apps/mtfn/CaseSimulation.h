#pragma once
// Simulating one evaluation case into a folder: shared by `mtfn simulate` and `mtfn demo`.
#include "Case/CaseData.h"
#include "Simulation/CaseScenario.h"
#include "Simulation/FluoroSimulator.h"
#include "Volume/Volume.h"

#include <string>
#include <vector>

namespace mtfn::cli {

struct CaseRequest {
  std::string ctPath; ///< the CT file or DICOM folder (linked, never copied)
  std::string outDir;
  FrameDefinition frame;
  CaseScenario scenario;
  int width = 1017, height = 1017;
  double pixelSpacing = 0.29; ///< mm at the detector
  double sid = 1000;          ///< mm
  SimulationOptions simulation;
  bool displayDomain = true; ///< fluoro.png (uint16 counts) or fluoro.mha (line integral)
  std::vector<Vec3> targets; ///< empty: sample bone targets from the CT
  int targetCount = 20;
};

struct CaseSummary {
  int fiducialsInView = 0;
  int targets = 0;
  double renderSeconds = 0;
};

/// Render and write the case folder (IO/CaseFolder.h's writeCase, with preview.png) and its
/// simulation.json. `ct` is the already loaded volume of ctPath.
CaseSummary simulateCaseFolder(const CaseRequest& request, const VolumeF& ct);

} // namespace mtfn::cli
