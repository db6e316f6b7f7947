// mtfn read-monitor: the SID and C-arm angles shown on a grabbed monitor frame, by OCR of
// the fields of a monitor layout, or of a layout found on the frame (Docs/Monitor.md).
#include "CommandSupport.h"

#include "Core/Error.h"
#include "IO/JsonFields.h"
#include "IO/MonitorLayoutIO.h"
#include "Monitor/LayoutDiscovery.h"
#include "Monitor/MonitorCrop.h"
#include "Monitor/OverlayReader.h"

#include <nlohmann/json.hpp>

#include <ctime>
#include <filesystem>
#include <iostream>

namespace mtfn::cli {
namespace {

using jsonfields::toJsonOrNull;

struct ReadMonitorOptions {
  std::string frame, layout, writeLayout, tessdata, language = "eng";
  bool json = false;
};

nlohmann::json rectJson(const cv::Rect& r) { return {r.x, r.y, r.width, r.height}; }

const char* shapeName(MonitorCrop::Shape s) {
  switch (s) {
    case MonitorCrop::Shape::Rectangle: return "rectangle";
    case MonitorCrop::Shape::Circle: return "circle";
    case MonitorCrop::Shape::Irregular: return "irregular";
  }
  return "irregular";
}

void run(const ReadMonitorOptions& o) {
  const cv::Mat frame = readMonitorFrame(o.frame);
  OverlayReaderOptions ro;
  ro.tessdataDir = o.tessdata;
  ro.language = o.language;
  OverlayReader reader(ro);

  MonitorLayout layout;
  MonitorCrop crop;
  nlohmann::json search;
  if (!o.layout.empty()) {
    layout = readMonitorLayout(monitorLayoutPath(o.layout));
    crop = cropForLayout(frame, layout);
  } else {
    ScopedTimer t("layout search");
    const std::clock_t cpu0 = std::clock(); // CPU time beside the wall time: a busy machine inflates the latter
    crop = findFluoroRegion(frame);
    const LayoutSearchResult found = discoverMonitorLayout(reader, frame, crop);
    log("layout search CPU: " + std::to_string(double(std::clock() - cpu0) / CLOCKS_PER_SEC) + " s");
    search = nlohmann::json::array();
    for (const LayoutSearchLine& l : found.lines)
      search.push_back({{"box", rectJson(l.box)}, {"text", l.text}, {"kind", l.kind}});
    if (found.layout.fields.empty())
      throw ProcessingError(o.frame +
                            ": no known label (SID, LAO/RAO, CRA/CAU, KRA/KAU, zoom) found outside the "
                            "fluoroscopic region; give a layout with --layout");
    layout = found.layout;
    log("layout found: " + std::to_string(layout.fields.size()) + " field(s)");
  }
  if (!o.writeLayout.empty()) writeMonitorLayout(layout, o.writeLayout);

  const MonitorReading reading = reader.read(frame, layout);
  nlohmann::json fields = nlohmann::json::array();
  for (const FieldReading& f : reading.fields)
    fields.push_back({{"name", f.name},
                      {"kind", monitorFieldKindName(f.kind)},
                      {"raw_text", f.rawText},
                      {"value", toJsonOrNull(f.value)},
                      {"valid", f.valid},
                      {"held", f.held},
                      {"region", rectJson(f.region)},
                      {"confidence", f.confidence},
                      {"min_symbol_confidence", f.minSymbolConfidence},
                      {"flags", f.flags}});
  nlohmann::json j = {{"sid_mm", toJsonOrNull(reading.sidMm)},
                      {"primary_deg", toJsonOrNull(reading.primaryDeg)},
                      {"secondary_deg", toJsonOrNull(reading.secondaryDeg)},
                      {"zoom_mm", toJsonOrNull(reading.zoomMm)},
                      {"fields", fields},
                      {"flags", reading.flags},
                      {"layout", layout.name.empty() ? o.layout : layout.name}};
  nlohmann::json c = {{"found", crop.found}, {"flags", crop.flags}};
  if (crop.found) {
    c["rect"] = rectJson(crop.rect);
    c["shape"] = shapeName(crop.shape);
    if (crop.shape == MonitorCrop::Shape::Circle) {
      c["circle_centre"] = {crop.circleCentre.x, crop.circleCentre.y};
      c["circle_radius"] = crop.circleRadius;
    }
  }
  j["fluoro_region"] = c;
  if (!search.is_null()) j["layout_search"] = search;

  if (o.json) {
    std::cout << j.dump() << "\n";
  } else {
    auto show = [](const std::optional<double>& v) { return v ? std::to_string(*v) : std::string("(none)"); };
    std::cout << "sid_mm: " << show(reading.sidMm) << "\nprimary_deg: " << show(reading.primaryDeg)
              << "\nsecondary_deg: " << show(reading.secondaryDeg) << "\n";
    for (const FieldReading& f : reading.fields) {
      std::cout << "  " << f.name << ": \"" << f.rawText << "\" value " << show(f.value) << " confidence "
                << f.confidence << " region [" << f.region.x << ", " << f.region.y << ", " << f.region.width << ", "
                << f.region.height << "]";
      for (const std::string& fl : f.flags) std::cout << " " << fl;
      std::cout << "\n";
    }
    std::cout << "flags:";
    for (const std::string& fl : reading.flags) std::cout << " " << fl;
    std::cout << "\n";
  }
  // Flagged when the SID or an angle of the layout was not read validly from this frame.
  for (const FieldReading& f : reading.fields)
    if ((f.kind == MonitorFieldKind::Sid || f.kind == MonitorFieldKind::Primary ||
         f.kind == MonitorFieldKind::Secondary) &&
        !f.valid)
      setExitCode(Flagged);
}

void addReadMonitorCommand(CLI::App& app) {
  auto o = std::make_shared<ReadMonitorOptions>();
  auto* sub = app.add_subcommand("read-monitor", "SID and C-arm angles from a grabbed monitor frame by OCR");
  sub->add_option("FRAME", o->frame, "the grabbed frame (PNG, JPEG, TIFF, BMP; grey or colour)")->required();
  sub->add_option("--layout", o->layout,
                  "monitor layout JSON, or a bundled layout's name (simulated, angio-side-panel); "
                  "without it the frame is searched for the known labels");
  sub->add_option("--write-layout", o->writeLayout, "save the layout used (the one found, without --layout)");
  sub->add_option("--tessdata", o->tessdata, "Tesseract's tessdata folder (default $TESSDATA_PREFIX, else Debian's)");
  sub->add_option("--language", o->language, "Tesseract language(s), e.g. eng or eng+deu")->capture_default_str();
  sub->add_flag("--json", o->json, "JSON on stdout");
  sub->callback([o] { run(*o); });
}

const CommandRegistration reg{"read-monitor", &addReadMonitorCommand};
} // namespace
} // namespace mtfn::cli
