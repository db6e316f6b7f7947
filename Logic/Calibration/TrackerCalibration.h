#pragma once
// Tracker-to-frame calibration T_MT^FG ("TrackerToFG"): maps tracker (MT) coordinates to
// the mounting-frame design frame FG (Docs/Conventions.md "The mounting frame (FG)"), in mm.
//
// FG side: a CT of the pyramid standing on the physical frame. The 19 aluminium
// fiducials register the CT to the frame definition (T_FG^CT, by order-free matching),
// and the 13 acetal sphere centroids of the same CT, mapped through T_CT^FG = (T_FG^CT)^-1,
// are the spheres' FG coordinates: where the pyramid really stands on the frame, not
// where its definition nominally puts it.
// MT side: the stylus tip on each sphere, in protocol order (ascending sphere id), either
// digitised points or dwells of a tracked recording (DwellDetection.h).
// Then a distance-matrix consistency check and the paired-point fit (PointRegistration).
#include "Calibration/DwellDetection.h"
#include "Calibration/PointRegistration.h"
#include "Calibration/SphereExtraction.h"
#include "Case/CaseData.h"
#include "Volume/Volume.h"

#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace mtfn {

struct PyramidLocationOptions {
  /// Expected core HU windows; default sphereOptionsFor(definition HU) (see SphereExtraction.h).
  std::optional<std::pair<double, double>> fiducialWindowHU, sphereWindowHU;
  PointMatchOptions fiducialMatch, sphereMatch;
};

struct PyramidInFG {
  Mat4 ctToFG = Mat4::Identity(); ///< T_CT^FG from the aluminium fiducials
  SphereIdentification fiducials; ///< the 19 Al fiducials in the CT
  SphereIdentification spheres;   ///< the pyramid's acetal spheres in the CT
  /// Pyramid spheres in ascending id order (the digitisation protocol order):
  std::vector<int> ids;
  std::vector<Vec3> centersFG; ///< T_CT^FG * CT centroid; NaN when not found in the CT
  std::vector<bool> found;
};

/// Locate the frame and the pyramid spheres in a calibration CT (HU, LPS).
/// ProcessingError when the fiducials or the spheres cannot be identified.
PyramidInFG locatePyramidInFG(const VolumeF& ct, const FrameDefinition& frame, const PyramidDefinition& pyramid,
                              const PyramidLocationOptions& options = {});

struct DistanceCheck {
  double maxDisagreementMm = 0;             ///< max over pairs of |d_MT(i,j) - d_FG(i,j)|
  std::vector<double> medianDisagreementMm; ///< per point, median over its pairs
};

/// Compare the inter-point distance matrices of two paired sets (rigid motions keep
/// distances). A point whose median disagreement exceeds `toleranceMm` "looks wrong":
/// ProcessingError naming its id (and the others above tolerance). The median makes one
/// bad point visible without blaming its partners, and is insensitive to ~0.3 mm noise.
DistanceCheck checkDistanceConsistency(const std::vector<Vec3>& trackerPoints, const std::vector<Vec3>& fgPoints,
                                       const std::vector<int>& ids, double toleranceMm = 1.0);

struct TrackerCalibrationOptions {
  double distanceToleranceMm = 1.0;
  double maxFreMm = 1.0; ///< a larger FRE is flagged ("fre_high"), not refused
  PointRegistrationOptions registration;
};

struct TrackerCalibrationResult {
  Mat4 trackerToFG = Mat4::Identity(); ///< T_MT^FG
  PointRegistrationResult fit;         ///< moving = MT points, fixed = FG points
  DistanceCheck distances;
  std::vector<int> ids; ///< sphere id of each fitted pair
  std::vector<Vec3> trackerPoints, fgPoints;
  std::vector<std::string> flags; ///< "fre_high", "scale_far_from_1"
};

/// Fit T_MT^FG to paired points (same order, `ids` naming them). InputError for
/// mismatched sizes or fewer than 3 pairs; ProcessingError when the distance check fails
/// or the fit is degenerate.
TrackerCalibrationResult calibrateTracker(const std::vector<Vec3>& trackerPoints, const std::vector<Vec3>& fgPoints,
                                          const std::vector<int>& ids, const TrackerCalibrationOptions& options = {});

/// Pair protocol-ordered stylus points (one per pyramid sphere, ascending id) with the
/// spheres found in the CT; spheres missing from the CT are dropped (their ids in
/// `dropped`). InputError when the counts differ.
void pairWithSpheres(const std::vector<Vec3>& stylusPoints, const PyramidInFG& pyramid, std::vector<Vec3>& trackerOut,
                     std::vector<Vec3>& fgOut, std::vector<int>& idsOut, std::vector<int>* dropped = nullptr);

/// Stylus tip positions in MT (T_Stylus^MT r_tip) for dwell detection.
std::vector<Vec3> tipPositions(const std::vector<Mat4>& stylusToTracker, const Vec3& tipInStylus);

/// One dwell per pyramid sphere found in the CT, in ascending id order. With exactly as
/// many dwells as spheres the protocol order is used; with more, the dwells are matched
/// to the FG sphere positions without order (PointMatching) and the extra ones (pauses
/// off the pyramid) are returned in `ignored`; with fewer, ProcessingError.
std::vector<Vec3> dwellsForSpheres(const std::vector<Dwell>& dwells, const PyramidInFG& pyramid,
                                   std::vector<int>* ignored = nullptr);

} // namespace mtfn
