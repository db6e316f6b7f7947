// mtfn igtl-receive: connect to an OpenIGTLink server (PlusServer) for a while and report
// what arrives, per device: the first check that Plus streams (Docs/OpenIGTLink.md).
#include "CommandSupport.h"

#include "Core/Error.h"
#include "OpenIGTLink/IgtlClient.h"
#include "OpenIGTLink/MessageContent.h"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <thread>

namespace mtfn::cli {
namespace {

using namespace mtfn::igtlink;

struct ReceiveOptions {
  std::string host = "127.0.0.1";
  int port = 18944;
  double duration = 5;
  bool json = false, v1 = false, tdata = false;
};

const char* scalarName(int t) {
  switch (t) {
    case 2: return "int8";
    case 3: return "uint8";
    case 4: return "int16";
    case 5: return "uint16";
    case 6: return "int32";
    case 10: return "float32";
    case 11: return "float64";
    default: return "?";
  }
}

std::string fixed(double x, int digits) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", digits, x);
  return b;
}

void run(const ReceiveOptions& o) {
  if (!(o.duration > 0)) throw InputError("--duration must be positive");
  ClientOptions co;
  co.host = o.host;
  co.port = o.port;
  co.requestVersion2 = !o.v1;
  if (o.tdata) co.sendOnConnect.push_back({"STT_TDATA", "", 0, encodeStartTrackingData(0, ""), {}, 0});
  auto store = std::make_shared<DeviceStore>();
  IgtlClient client(co, store);
  log("listening to " + o.host + ":" + std::to_string(o.port) + " for " + fixed(o.duration, 1) + " s" +
      (o.v1 ? " (header version 1 only)" : " (asking for header version 2)"));
  client.start();
  std::this_thread::sleep_for(std::chrono::duration<double>(o.duration));
  client.stop();
  const ClientStats st = client.stats();
  const auto devices = store->report();
  if (st.connects == 0)
    throw ProcessingError("could not connect to " + o.host + ":" + std::to_string(o.port) + " within " +
                          fixed(o.duration, 1) + " s (" + std::to_string(st.connectFailures) +
                          " attempts): " + st.lastError);

  std::vector<std::string> flags;
  uint64_t total = 0, deviceErrors = 0;
  for (const auto& d : devices) {
    total += d.counters.messages;
    deviceErrors += d.counters.badCrc + d.counters.malformed;
  }
  if (total == 0) flags.push_back("nothing_received");
  if (deviceErrors > 0) flags.push_back("bad_messages");
  if (st.outOfSync + st.oversized + st.truncated > 0) flags.push_back("stream_errors");
  if (st.disconnects > 1 || st.connects > 1) flags.push_back("reconnected");

  if (o.json) {
    nlohmann::json j{{"host", o.host},
                     {"port", o.port},
                     {"duration_s", o.duration},
                     {"connects", st.connects},
                     {"connect_failures", st.connectFailures},
                     {"disconnects", st.disconnects},
                     {"messages", st.messages},
                     {"bad_crc", st.badCrc},
                     {"malformed", st.malformed},
                     {"skipped_unknown", st.skippedUnknown},
                     {"out_of_sync", st.outOfSync},
                     {"oversized", st.oversized},
                     {"truncated", st.truncated},
                     {"last_error", st.lastError},
                     {"flags", flags}};
    nlohmann::json list = nlohmann::json::array();
    for (const auto& d : devices) {
      nlohmann::json e{{"name", d.deviceName},
                       {"type", d.type},
                       {"count", d.counters.messages},
                       {"rate_hz", d.counters.ratePerSecond},
                       {"header_version", d.counters.lastHeaderVersion},
                       {"bad_crc", d.counters.badCrc},
                       {"malformed", d.counters.malformed},
                       {"skipped_unknown", d.counters.skippedUnknown}};
      if (!d.counters.lastError.empty()) e["last_error"] = d.counters.lastError;
      if (d.latest) {
        const DeviceSample& s = *d.latest;
        e["last_timestamp"] = s.senderTime;
        if (s.transform) {
          e["translation_mm"] = {(*s.transform)(0, 3), (*s.transform)(1, 3), (*s.transform)(2, 3)};
          e["tool_status"] = s.toolStatus.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.toolStatus);
        }
        if (s.image) {
          e["image_size"] = {s.image->size[0], s.image->size[1], s.image->size[2]};
          e["image_components"] = s.image->components;
          e["image_scalar"] = scalarName(s.image->scalarType);
          e["image_spacing_mm"] = {s.image->spacing[0], s.image->spacing[1], s.image->spacing[2]};
        }
        if (!s.trackingData.empty()) {
          nlohmann::json tools = nlohmann::json::array();
          for (const auto& t : s.trackingData) tools.push_back(t.name);
          e["tools"] = tools;
        }
        if (s.status)
          e["status"] = {
              {"code", s.status->code}, {"name", statusCodeName(s.status->code)}, {"message", s.status->message}};
        if (s.text) e["text"] = s.text->text;
      }
      list.push_back(e);
    }
    j["devices"] = list;
    std::cout << j.dump() << std::endl;
  } else {
    std::ostringstream s;
    s << "connected to " << o.host << ":" << o.port << " (" << st.connects << " connection"
      << (st.connects == 1 ? "" : "s") << ", " << st.connectFailures << " failed attempts), " << st.messages
      << " messages in " << fixed(o.duration, 1) << " s\n";
    char line[512];
    std::snprintf(line, sizeof line, "%-20s %-10s %7s %8s %18s %3s  %s\n", "device", "type", "count", "rate_Hz",
                  "last_timestamp_s", "hdr", "value / errors");
    s << line;
    for (const auto& d : devices) {
      std::string value;
      if (d.latest) {
        const DeviceSample& x = *d.latest;
        if (x.transform)
          value = "t = (" + fixed((*x.transform)(0, 3), 2) + ", " + fixed((*x.transform)(1, 3), 2) + ", " +
                  fixed((*x.transform)(2, 3), 2) + ") mm, status " + (x.toolStatus.empty() ? "n/a (v1)" : x.toolStatus);
        if (x.image)
          value = std::to_string(x.image->size[0]) + "x" + std::to_string(x.image->size[1]) + "x" +
                  std::to_string(x.image->size[2]) + " " + scalarName(x.image->scalarType) +
                  (x.image->components == 3   ? " RGB"
                   : x.image->components == 1 ? " grey"
                                              : "") +
                  ", " + fixed(x.image->spacing[0], 3) + " mm/px";
        if (!x.trackingData.empty()) value = std::to_string(x.trackingData.size()) + " tools";
        if (x.status)
          value = statusCodeName(x.status->code) + (x.status->message.empty() ? "" : ": " + x.status->message);
        if (x.text) value = "\"" + x.text->text.substr(0, 60) + "\"";
      }
      std::string errors;
      if (d.counters.badCrc) errors += " bad CRC " + std::to_string(d.counters.badCrc) + ";";
      if (d.counters.malformed)
        errors += " malformed " + std::to_string(d.counters.malformed) + " (" + d.counters.lastError + ");";
      if (d.counters.skippedUnknown)
        errors += " skipped " + std::to_string(d.counters.skippedUnknown) + " (type not decoded);";
      std::snprintf(line, sizeof line, "%-20s %-10s %7llu %8.2f %18s %3s  %s%s\n",
                    d.deviceName.empty() ? "(no name)" : d.deviceName.c_str(), d.type.c_str(),
                    static_cast<unsigned long long>(d.counters.messages), d.counters.ratePerSecond,
                    d.latest ? fixed(d.latest->senderTime, 3).c_str() : "-",
                    ("v" + std::to_string(d.counters.lastHeaderVersion)).c_str(), value.c_str(), errors.c_str());
      s << line;
    }
    if (st.outOfSync + st.oversized + st.truncated + st.disconnects > 0)
      s << "stream: " << st.outOfSync << " out of sync, " << st.oversized << " oversized, " << st.truncated
        << " cut short, " << st.disconnects << " disconnects" << (st.lastError.empty() ? "" : "; last: " + st.lastError)
        << "\n";
    if (!flags.empty()) {
      s << "flagged:";
      for (const auto& f : flags) s << " " << f;
      s << "\n";
    }
    std::cout << s.str();
  }
  if (!flags.empty() && !(flags.size() == 1 && flags[0] == "reconnected")) setExitCode(Flagged);
}

void addIgtlReceiveCommand(CLI::App& app) {
  auto o = std::make_shared<ReceiveOptions>();
  auto* cmd = app.add_subcommand(
      "igtl-receive",
      "Connect to an OpenIGTLink server (PlusServer) and report per device: message count, rate, last timestamp, image size, "
      "transform translation, tool status, header version, errors. Exit 3 when it cannot connect, 4 when nothing or "
      "bad messages arrived.");
  cmd->add_option("--host", o->host, "Server address")->capture_default_str();
  cmd->add_option("--port", o->port, "Server port")->capture_default_str()->check(CLI::Range(1, 65535));
  cmd->add_option("--duration", o->duration, "Seconds to listen")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_flag(
      "--v1", o->v1,
      "Stay a header-version-1 client (by default a version-2 GET_STATUS asks Plus for v2 and its tool status)");
  cmd->add_flag("--tdata", o->tdata, "Send STT_TDATA after connecting (PlusServer then also streams TDATA)");
  cmd->add_flag("--json", o->json, "Print one JSON object on stdout (logs stay on stderr)");
  cmd->callback([o] { run(*o); });
}

const CommandRegistration reg{"igtl-receive", &addIgtlReceiveCommand};
} // namespace
} // namespace mtfn::cli
