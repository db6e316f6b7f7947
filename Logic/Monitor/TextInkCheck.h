#pragma once
// What Tesseract read checked against the ink of the rendering it read, for the misreads
// that every rendering of one engine shares (Docs/Monitor.md "How a value becomes valid"):
// a decimal point the LSTM dropped ("17.8" read as "178", a valid angle) and a monospaced
// font's dotted zero read as a 6 ("LAO 0" as "LAO 6"), which no agreement of renderings
// catches. The marks are found by connected components, independently of the
// recogniser.
#include "Monitor/OverlayReader.h"

#include <opencv2/core.hpp>

#include <vector>

namespace mtfn {

/// Marks of a rendering (CV_8U, dark ink on a white background, as Tesseract is shown it) that
/// are a decimal point or a comma: a small blob on the baseline of the line's tall glyphs, with
/// a tall glyph close on either side, and no second dot above it (a colon's lower dot is not
/// one). Boxes in px of the rendering. The baseline and cap height are the medians of the tall
/// glyphs'; fewer than two tall glyphs give no marks.
std::vector<cv::Rect> decimalPointMarks(const cv::Mat& rendering);

/// The median height of the line's tall glyphs in `rendering`, px (0 when fewer than two).
double pointMarkCapHeight(const cv::Mat& rendering);

/// Whether a '.', ',' or ':' of `symbols` lies over each of `marks` (x extent, px of the
/// rendering Tesseract read; the symbol box widened by a third of `capPx` either side, since
/// the LSTM's boxes are approximate): false when the recogniser dropped or moved a point.
bool everyPointMarkRead(const std::vector<cv::Rect>& marks, double capPx, const std::vector<SymbolRead>& symbols);

/// Whether the glyph of `check` (the saturated rendering the point marks come from) under
/// `symbolBox` (px of `check`) has the opening of the digit read there: a '6' is open on the
/// right above its bowl, a '9' on the left below its bowl, where a 0 (dotted or slashed, as
/// monospaced fonts draw it) and an 8 are closed. Other characters, and a glyph that cannot be
/// told apart from its neighbours (touching glyphs, no tall glyph there), pass.
bool digitShapeAgrees(const cv::Mat& check, const cv::Rect& symbolBox, const std::string& digit);

/// The line's tall glyphs in `rendering` (connected components at least 0.6 times as tall
/// as the tallest; touching glyphs make one), px of the rendering.
std::vector<cv::Rect> tallGlyphs(const cv::Mat& rendering);

/// Whether each of `glyphs` (x extent, px of the rendering Tesseract read) lies under as many
/// letters' or digits' symbol boxes as it is wide for: one, and one more for every 1.3
/// `capPx` of its width (touching glyphs make one blob; a lower-case m, the widest glyph of
/// the overlays, is about 1.25 cap heights wide in a bold font). False when the recogniser
/// left a glyph out ("2° LAO" read for "96.2° LAO", the "96." one blurred blob).
bool everyGlyphRead(const std::vector<cv::Rect>& glyphs, double capPx, const std::vector<SymbolRead>& symbols);

} // namespace mtfn
