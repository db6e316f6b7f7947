// Overlay field parsing (Logic/Monitor/FieldParsing.h). Oracle: the values the texts
// state, worked out by hand (cm -> mm, RAO/CAU/KAU negative), and the refusals a wrong
// value would otherwise slip through (a label and a sign together, no unit, out of range).
#include "TestSupport.h"

#include "Monitor/FieldParsing.h"

namespace {

using namespace mtfn;

MonitorField fieldOf(MonitorFieldKind kind, const std::string& unit = "") {
  MonitorField f;
  f.kind = kind;
  f.name = monitorFieldKindName(kind);
  f.region = {0, 0, 0.1, 0.1};
  f.unit = unit;
  return f;
}

double valueOf(MonitorFieldKind kind, const std::string& text, const std::string& unit = "") {
  const ParsedField p = parseFieldText(fieldOf(kind, unit), text);
  EXPECT_TRUE(p.value.has_value()) << text << ": " << p.problem;
  return p.value.value_or(-12345);
}

std::string flagOf(MonitorFieldKind kind, const std::string& text, const std::string& unit = "") {
  const ParsedField p = parseFieldText(fieldOf(kind, unit), text);
  EXPECT_FALSE(p.value.has_value()) << text;
  return p.flag;
}

TEST(MonitorParsing, NormalizesCaseSpacesCommaAndDegreeSign) {
  EXPECT_EQ(normalizeOverlayText("  Sid:   105,5 cm "), "SID: 105.5 CM");
  EXPECT_EQ(normalizeOverlayText("LAO 30\xC2\xB0"), "LAO 30");
  EXPECT_EQ(normalizeOverlayText(""), "");
}

TEST(MonitorParsing, SidInCentimetresAndMillimetres) {
  EXPECT_DOUBLE_EQ(valueOf(MonitorFieldKind::Sid, "SID 100 cm"), 1000);
  EXPECT_DOUBLE_EQ(valueOf(MonitorFieldKind::Sid, "SID: 105,5 cm"), 1055);
  EXPECT_DOUBLE_EQ(valueOf(MonitorFieldKind::Sid, "SID 1180mm"), 1180);
  EXPECT_DOUBLE_EQ(valueOf(MonitorFieldKind::Sid, "FDA 120 cm"), 1200);      // German: Fokus-Detektor-Abstand
  EXPECT_DOUBLE_EQ(valueOf(MonitorFieldKind::Sid, "SID 98", "cm"), 980);     // the layout's unit
  EXPECT_DOUBLE_EQ(valueOf(MonitorFieldKind::Sid, "SID 980 mm", "cm"), 980); // the text's unit wins
}

TEST(MonitorParsing, AnglesWithEnglishAndGermanLabelsAndSigns) {
  EXPECT_DOUBLE_EQ(valueOf(MonitorFieldKind::Primary, "LAO 30\xC2\xB0"), 30);
  EXPECT_DOUBLE_EQ(valueOf(MonitorFieldKind::Primary, "RAO 12.5"), -12.5);
  EXPECT_DOUBLE_EQ(valueOf(MonitorFieldKind::Primary, "45\xC2\xB0 RAO"), -45);
  EXPECT_DOUBLE_EQ(valueOf(MonitorFieldKind::Primary, "+15"), 15);
  EXPECT_DOUBLE_EQ(valueOf(MonitorFieldKind::Primary, "-7.5"), -7.5);
  EXPECT_DOUBLE_EQ(valueOf(MonitorFieldKind::Primary, "0"), 0);
  EXPECT_DOUBLE_EQ(valueOf(MonitorFieldKind::Secondary, "CRA 20"), 20);
  EXPECT_DOUBLE_EQ(valueOf(MonitorFieldKind::Secondary, "CAU 5"), -5);
  EXPECT_DOUBLE_EQ(valueOf(MonitorFieldKind::Secondary, "KRA 10\xC2\xB0"), 10);
  EXPECT_DOUBLE_EQ(valueOf(MonitorFieldKind::Secondary, "KAUD 33"), -33);
  EXPECT_DOUBLE_EQ(valueOf(MonitorFieldKind::Secondary, "12\xC2\xB0 KAU"), -12);
}

TEST(MonitorParsing, RefusesWhatCouldBeAWrongValue) {
  EXPECT_EQ(flagOf(MonitorFieldKind::Primary, "30"), "unparsed");     // no direction
  EXPECT_EQ(flagOf(MonitorFieldKind::Primary, "LAO -5"), "unparsed"); // label and sign contradict
  EXPECT_EQ(flagOf(MonitorFieldKind::Primary, "CRA 10"), "unparsed"); // the other axis' label
  EXPECT_EQ(flagOf(MonitorFieldKind::Secondary, "LAO 10"), "unparsed");
  EXPECT_EQ(flagOf(MonitorFieldKind::Sid, "SID 100"), "no_unit");
  EXPECT_EQ(flagOf(MonitorFieldKind::Sid, "SID 10 cm"), "out_of_range"); // 100 mm
  EXPECT_EQ(flagOf(MonitorFieldKind::Sid, "SID 1000 cm"), "out_of_range");
  EXPECT_EQ(flagOf(MonitorFieldKind::Secondary, "CRA 120"), "out_of_range");
  EXPECT_EQ(flagOf(MonitorFieldKind::Sid, "SlD 1OO cm"), "unparsed"); // misread letters
  EXPECT_EQ(flagOf(MonitorFieldKind::Sid, ""), "unparsed");
}

TEST(MonitorParsing, LayoutPatternAndRange) {
  MonitorField f = fieldOf(MonitorFieldKind::Sid, "cm");
  f.pattern = "ABSTAND ([0-9]+)";
  EXPECT_DOUBLE_EQ(*parseFieldText(f, "Abstand 110").value, 1100);
  EXPECT_EQ(parseFieldText(f, "SID 110 cm").flag, "unparsed");
  f.min = 1050;
  f.max = 1200;
  EXPECT_EQ(parseFieldText(f, "Abstand 100").flag, "out_of_range");
  MonitorField kv = fieldOf(MonitorFieldKind::Extra);
  EXPECT_FALSE(parseFieldText(kv, "72 kV").value.has_value()); // no pattern: text only
  kv.pattern = "([0-9]{2,3}) ?KV";
  EXPECT_DOUBLE_EQ(*parseFieldText(kv, "72 kV").value, 72);
}

} // namespace

namespace {

// Misreadings that cannot change the value are taken (a SID label's letters, a unit cut to
// its first letter, punctuation after the last glyph); those that could are not.
TEST(MonitorParsing, TakesConfusionsThatCannotChangeTheValue) {
  using mtfn::MonitorField;
  using mtfn::MonitorFieldKind;
  auto value = [](MonitorFieldKind k, const std::string& text) {
    MonitorField f;
    f.name = "f";
    f.kind = k;
    return mtfn::parseFieldText(f, text);
  };
  EXPECT_DOUBLE_EQ(*value(MonitorFieldKind::Sid, "S1D 100 cm").value, 1000);
  EXPECT_DOUBLE_EQ(*value(MonitorFieldKind::Sid, "SD: 111 cm").value, 1110);
  EXPECT_DOUBLE_EQ(*value(MonitorFieldKind::Sid, "SS 971 mm").value, 971);
  EXPECT_DOUBLE_EQ(*value(MonitorFieldKind::Sid, "SID 113c").value, 1130);
  EXPECT_DOUBLE_EQ(*value(MonitorFieldKind::Sid, "SID: 959 m").value, 959);
  EXPECT_DOUBLE_EQ(*value(MonitorFieldKind::Primary, "LAO 46.").value, 46);
  EXPECT_DOUBLE_EQ(*value(MonitorFieldKind::Primary, "RAO 95,").value, -95);
  // A unit read as the other one lands outside the SID's range; a label glued to the digits
  // could have swallowed one.
  EXPECT_EQ(value(MonitorFieldKind::Sid, "SID 91 m").flag, "out_of_range");
  EXPECT_EQ(value(MonitorFieldKind::Sid, "SS100 cm").flag, "unparsed");
}

} // namespace

namespace {

TEST(MonitorParsing, RefusesALeadingZero) {
  mtfn::MonitorField f;
  f.name = "primary";
  f.kind = mtfn::MonitorFieldKind::Primary;
  EXPECT_EQ(mtfn::parseFieldText(f, "LAO 04.4").flag, "unparsed"); // "94.4" with its 9 misread
  EXPECT_EQ(mtfn::parseFieldText(f, "LAO 06").flag, "unparsed");
  EXPECT_DOUBLE_EQ(*mtfn::parseFieldText(f, "LAO 0.4").value, 0.4);
  EXPECT_DOUBLE_EQ(*mtfn::parseFieldText(f, "LAO 0").value, 0);
}

} // namespace
