// sintonia-recorder: records the loops' sample streams, experiment markers and gain commits into
// crash-safe MCAP files, and answers dataset requests. SIGTERM or SIGINT closes every file cleanly.
// Exit codes (daemon::run): 0 stopped; 2 bad flags; 1 transport failure.
#include <charconv>
#include <chrono>
#include <iostream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "sintonia/daemon/daemon.h"
#include "sintonia/daemon/run.h"
#include "sintonia/daemon/systemd_notify.h"
#include "sintonia/recorder/compression.h"
#include "sintonia/recorder/recorder_node.h"

namespace {

constexpr const char* kDescription = R"(Records every loop's samples (or those given with --loops) into
DIR/<asset>/<loop>/<start_ns>_<n>.mcap, and answers dataset requests over DDS, sending the dataset
file in chunks (services/recorder/README.md). SIGTERM/SIGINT closes the files cleanly. After a kill -9
(at most the open chunk is lost), the next start recovers the torn file in place and counts the hole
since its last sample as a gap; a file that does not parse is renamed <name>.mcap.quarantined.)";

std::int64_t parse_int(const std::string& flag, const std::string& value) {
  std::int64_t v = 0;
  auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), v);
  if (ec != std::errc() || end != value.data() + value.size() || v < 0) {
    throw std::invalid_argument(flag + " must be a non-negative integer (got '" + value + "')");
  }
  return v;
}

std::vector<std::string> split(const std::string& list) {
  std::vector<std::string> out;
  std::stringstream s(list);
  for (std::string item; std::getline(s, item, ',');) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  namespace sr = sintonia::recorder;
  namespace st = sintonia::transport;
  namespace sd = sintonia::daemon;
  sr::NodeConfig config;
  sd::Service s;
  s.program = "sintonia-recorder";
  s.synopsis = "--output DIR [options] [transport flags]";
  s.description = kDescription;
  s.flags = [&](CLI::App& app) {
    sr::RecorderConfig& rec = config.recorder;
    app.add_option("--output", rec.output_dir, "recordings root (required)")->type_name("DIR");
    app.add_option_function<std::string>(
           "--loops", [&rec](const std::string& v) { rec.loops = split(v); },
           "record only these loops (default: every loop that publishes)")
        ->type_name("A/L[,A/L...]");
    app.add_option_function<std::string>(
           "--compression",
           [&rec](const std::string& v) { rec.writer.compression = sr::mcap::parse_compression(v, "--compression"); },
           "none, zstd (default) or lz4")
        ->type_name("C");
    app.add_option_function<std::string>(
           "--rotate-mb",
           [&rec](const std::string& v) { rec.rotate_bytes = static_cast<std::uint64_t>(parse_int("--rotate-mb", v)) << 20; },
           "start a new file after N MiB (default 512; 0 = never)")
        ->type_name("N");
    app.add_option_function<std::string>(
           "--rotate-s", [&rec](const std::string& v) { rec.rotate_period_ns = parse_int("--rotate-s", v) * 1'000'000'000; },
           "start a new file after N seconds (default 3600; 0 = never)")
        ->type_name("N");
    app.add_option_function<std::string>(
           "--chunk-flush-ms",
           [&rec](const std::string& v) { rec.chunk_flush_period_ns = parse_int("--chunk-flush-ms", v) * 1'000'000; },
           "close a chunk open this long, bounding what a crash loses (default 1000)")
        ->type_name("N");
    app.add_option_function<std::string>(
           "--sync",
           [&](const std::string& v) {
             if (v == "inline") config.sync = sr::SyncMode::kInline;
             else if (v == "background") config.sync = sr::SyncMode::kBackground;
             else if (v == "off") config.sync = sr::SyncMode::kOff;
             else throw std::invalid_argument("--sync must be inline, background or off (got '" + v + "')");
           },
           "fdatasync per chunk (default background)")
        ->type_name("inline|background|off");
    app.add_option("--id", config.service_id, "service id in heartbeats (default recorder)")->type_name("NAME");
  };
  s.configure = [&] {
    if (config.recorder.output_dir.empty()) throw std::invalid_argument("--output DIR is required (see --help)");
    config.recorder.validate();
  };
  s.serve = [&](st::Config& tconfig) {
    tconfig.participant_name = "sintonia-recorder";
    config.vendor = std::string(st::to_string(tconfig.backend));
    auto transport = st::make_transport(tconfig);
    sr::RecorderNode node(*transport, config);
    sd::ready("sintonia-recorder: recording into " + config.recorder.output_dir + " (" + config.vendor + ", domain " +
              std::to_string(tconfig.domain_id) + ")");
    sd::Watchdog watchdog;
    while (!sd::stop_requested()) {
      watchdog.tick();
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    sd::notify("STOPPING=1");
    node.stop();
    std::cout << "sintonia-recorder: files closed" << std::endl;
    return 0;
  };
  return sd::run(s, argc, argv);
}
