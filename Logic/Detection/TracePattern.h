#pragma once
// The FG's coil traces (and any other long thin structure: wires, a needle's shaft, rib
// and vessel edges) as a background to remove before the spheres are sought (Docs/Pose.md
// "Detection"). A trace is a line, a sphere a disc: a grey opening by a line segment longer
// than any sphere's blob keeps every structure that holds such a segment along it (the
// traces along that direction, and everything broad) and removes the discs. The supremum
// of the openings over orientations keeps the traces of every direction, their crossings
// included (each line of a crossing holds its own segment), and under a sphere lying on a
// trace it keeps the trace's level (the segment reaches beyond the disc on both sides).
// Units: pixels of the image passed.
#include <opencv2/core.hpp>

namespace mtfn {

struct TracePatternOptions {
  double lengthPx = 40;  ///< segment length: longer than the largest expected blob
  int orientations = 12; ///< evenly over 180 deg (15 deg: a 3 px wide trace holds a 12 px tilted segment)
};

/// Supremum over orientations of grey openings of `image` (CV_32F) by line segments
/// (replicated borders). Always <= image; equal to it on lines, steps and broad structures.
/// `orientation`, when given, receives (CV_8U) the index k of the opening that gave each
/// pixel's value (its segment at k * 180 / orientations deg from the image's x axis,
/// toward +y).
cv::Mat lineOpeningSupremum(const cv::Mat& image, const TracePatternOptions& options = {},
                            cv::Mat* orientation = nullptr);

/// The line-shaped part of `image` above `base` (an opening by a shape wider than the
/// lines: what is broad), additive where lines cross: at each pixel, the sum over the
/// orientations that are maxima of the line openings' excess over `base` within two
/// orientation steps either side (circularly, ties to one side) of that excess where it
/// exceeds `floor` (noise). A single line counts once
/// (its own orientation's opening dominates its neighbours'); at a crossing each line's
/// orientation is a maximum of its own and both count, as their line integrals add (a
/// supremum would leave the crossing's excess as a blob). `orientation`, when given,
/// receives (CV_8U) the orientation index of the largest excess.
cv::Mat linePatternAbove(const cv::Mat& image, const cv::Mat& base, double floor,
                         const TracePatternOptions& options = {}, cv::Mat* orientation = nullptr);
/// The same with a floor per pixel (CV_32F, the image's size): the local noise.
cv::Mat linePatternAbove(const cv::Mat& image, const cv::Mat& base, const cv::Mat& floor,
                         const TracePatternOptions& options = {}, cv::Mat* orientation = nullptr);

} // namespace mtfn
