// The Plus configurations in Resources/Plus: well-formed XML (Python's ElementTree parses
// them) whose OpenIGTLink server sends the names the engine expects: the image as
// Image_Reference (Plus: <Image Name>_<EmbeddedTransformToFrame>), the three tools, port 18944,
// every sent transform backed by a tool of the configuration (or a replayed file).
#include "TestSupport.h"

#include "OpenIGTLink/SequenceReplay.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <set>
#include <sstream>

namespace {

/// "key value" lines printed by Python from the XML (python3 is a listed dependency).
std::string describe(const std::string& path) {
  const std::string script =
      "import sys, xml.etree.ElementTree as E\n"
      "r = E.parse(sys.argv[1]).getroot()\n"
      "s = r.find('PlusOpenIGTLinkServer')\n"
      "print('port', s.get('ListeningPort'))\n"
      "print('validonly', s.get('SendValidTransformsOnly'))\n"
      "for i in s.iter('Image'): print('image', i.get('Name') + '_' + i.get('EmbeddedTransformToFrame'))\n"
      "for t in s.iter('Transform'): print('send', t.get('Name'))\n"
      "for d in r.iter('DataSource'):\n"
      "  if d.get('Type') == 'Tool': print('tool', d.get('Id'))\n"
      "for d in r.iter('Device'): print('device', d.get('Type'))\n";
  const std::string cmd = "python3 -c \"$MTFN_PY\" '" + path + "' 2>&1";
  ::setenv("MTFN_PY", script.c_str(), 1);
  std::string out;
  if (FILE* p = ::popen(cmd.c_str(), "r")) {
    char buf[512];
    while (std::fgets(buf, sizeof buf, p)) out += buf;
    if (::pclose(p) != 0) out = "error " + out;
  }
  return out;
}

} // namespace

TEST(IGTLPlusConfigs, ServersSendTheNamesTheEngineExpects) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(MTFN_SOURCE_DIR) / "Resources" / "Plus";
  int checked = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() != ".xml") continue;
    ++checked;
    const std::string d = describe(entry.path().string());
    SCOPED_TRACE(entry.path().filename().string() + ":\n" + d);
    ASSERT_EQ(d.rfind("error", 0), std::string::npos);
    std::istringstream in(d);
    std::string key, value;
    std::set<std::string> sent, tools, images, devices;
    std::string port, validOnly;
    while (in >> key >> value) {
      if (key == "port") port = value;
      if (key == "validonly") validOnly = value;
      if (key == "image") images.insert(value);
      if (key == "send") sent.insert(value);
      if (key == "tool") tools.insert(value);
      if (key == "device") devices.insert(value);
    }
    EXPECT_EQ(port, "18944");
    EXPECT_EQ(validOnly, "true");
    EXPECT_EQ(images, std::set<std::string>{mtfn::igtlink::ReplayOptions{}.imageDevice});
    EXPECT_EQ(sent, (std::set<std::string>{"NeedleToTracker", "StylusToTracker", "ReferenceToTracker"}));
    if (devices.count("SavedDataSource") == 0) {
      for (const auto& s : sent) EXPECT_TRUE(tools.count(s.substr(0, s.find("To")))) << s << " has no tool";
    }
  }
  EXPECT_EQ(checked, 2);
}
