#pragma once
// Decomposition of a fluoroscopy image (line-integral domain, where the layers add) into
// an artifact-free image and a residual holding the mounting frame's artefacts: the
// aluminium fiducials and the FG's coil traces (Docs/Decomposition.md). The classical
// method needs no training:
//   1. fiducials: a blurred sphere-chord model (SphereModel.h) fitted at each detected or
//      predicted centre, with the neighbours' models removed, sizes and contrast checked
//      against the others (every sphere is the same aluminium);
//   2. coil traces: straight stretches found by their regularity and their averaged
//      cross-profile (CoilTraces.h), on the image without the spheres;
//   3. the spheres refitted on the image without the traces;
//   4. artifact-free = input - models; a sphere whose model does not fit (overlapping
//      another, cut by the image edge so far that the fit fails) is inpainted instead.
// residual = input - artifact-free, so the two always add up to the input exactly.
#include "Case/CaseData.h"
#include "Core/StepTimer.h"
#include "Decomposition/CoilTraces.h"
#include "Decomposition/SphereModel.h"
#include "Detection/FiducialDetector.h"

#include <opencv2/core.hpp>

#include <optional>
#include <string>
#include <vector>

namespace mtfn {

struct DecompositionOptions {
  bool fiducials = true, coils = true;
  /// Used to find the spheres when no seeds are given (expected sizes: set them from the
  /// geometry, see decompositionOptionsFor).
  FiducialDetectionOptions detection;
  CoilTraceOptions coil;
  /// Focal-spot and detector blur of the spheres' images (px, the pixel's box included).
  /// < 0: fitted on each sphere, then the median used for all (for images whose quantum
  /// noise is well below the spheres' contrast).
  double blurSigmaPx = 0.7;
  /// After the traces are removed, search again for spheres the first detection missed
  /// (a trace across a sphere hides it from the raw-image detector).
  bool redetect = true;
  /// A sphere's fitted peak line integral must lie within this fraction of the spheres'
  /// median (all are the same material and size; behind a torso at 2000 photons single
  /// fits scatter by +-25%), its radius within this fraction of its seed's; else it is
  /// inpainted (predicted seeds) or dropped (detected ones).
  double peakTolerance = 0.5, radiusTolerance = 0.3;
  /// The fits' priors (SphereFitOptions): centre (px) and radius (fraction of the seed's).
  double centrePriorPx = 1.0, radiusPrior = 0.03;
  /// Inpainting (cv::inpaint, Telea) radius, px.
  double inpaintRadiusPx = 4;
  int threads = 0; ///< 0 = all cores; the result does not depend on it
};

/// A seed's origin decides what happens to a sphere whose model does not fit.
enum class SeedKind {
  Detected, ///< a blob found in the image: may be anatomy; dropped when it does not fit
  Predicted ///< where a C-arm pose projects a fiducial: inpainted when it does not fit
};

struct DecomposedFiducial {
  SphereModel model; ///< fitted (or the seed, when inpainted)
  SeedKind seed = SeedKind::Detected;
  bool modelled = false; ///< true: its model was subtracted; false: its disc was inpainted
  double rmsInside = 0;  ///< residual RMS inside the disc after the fit (line integral)
};

struct FluoroDecomposition {
  cv::Mat artifactFree;                      ///< CV_32F line integral without the frame's artefacts
  cv::Mat residual;                          ///< CV_32F input - artifactFree: the fiducials and the coil traces
  cv::Mat fiducialImage;                     ///< CV_32F the subtracted sphere models
  cv::Mat coilImage;                         ///< CV_32F the subtracted traces
  cv::Mat inpainted;                         ///< CV_8U 255 where artifactFree was inpainted
  std::vector<DecomposedFiducial> fiducials; ///< the spheres kept (modelled or inpainted)
  int seedsDropped = 0;                      ///< detected blobs that were not fiducials
  std::vector<CoilTrace> coilTraces;
  /// "fiducial_inpainted" (a sphere's model did not fit), "no_fiducials" (none found),
  /// "no_coil_traces" (coils asked for, none found).
  std::vector<std::string> flags;
  double blurSigmaPx = 0; ///< the blur used for the spheres
  /// Wall and CPU ms per step: "detect" (the seeds, when detected here), "spheres", "coils",
  /// "redetect", "refit", "compose".
  std::vector<StepTime> timing;
};

/// Decompose with the spheres found by detectFiducials(lineIntegral, options.detection).
/// Throws InputError for an image that is empty, not CV_32FC1 or not finite.
FluoroDecomposition decomposeFluoro(const cv::Mat& lineIntegral, const DecompositionOptions& options = {});

/// Decompose with given sphere seeds (centre px, diameter px), e.g. from a detector run
/// or predictedFiducials().
FluoroDecomposition decomposeFluoro(const cv::Mat& lineIntegral, const std::vector<FiducialDetection>& seeds,
                                    SeedKind kind, const DecompositionOptions& options = {});

/// The fiducials' projections for a C-arm pose T_FG^Source: centre and apparent diameter
/// D f / z (px) of each one whose disc touches the image, in frame order.
std::vector<FiducialDetection> predictedFiducials(const FrameDefinition& frame, const CArmCamera& camera,
                                                  const Mat4& FGToSource);

/// Options for this C-arm and frame: the detector's expected sphere sizes and the trace
/// width of a coil of `coilWidthMm` in the FG. With a pose T_FG^Source, from the
/// fiducials' depths (+-20%) and the bottom layer's; without, for frame depths (source to
/// fiducial, mm) in [minDepth, maxDepth] and a trace at mid-range.
DecompositionOptions decompositionOptionsFor(const CArmCamera& camera, const FrameDefinition& frame,
                                             const std::optional<Mat4>& FGToSource = std::nullopt,
                                             double minDepth = 300, double maxDepth = 950, double coilWidthMm = 0.8);

} // namespace mtfn
