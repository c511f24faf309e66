// sintonia-recorder: records the loops' sample streams, experiment markers and gain commits into
// crash-safe MCAP files, and answers dataset requests. SIGTERM or SIGINT closes every file cleanly.
#include <charconv>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "sintonia/recorder/compression.h"
#include "sintonia/daemon/daemon.h"
#include "sintonia/log/log.h"
#include "sintonia/recorder/compression.h"
#include "sintonia/recorder/recorder_node.h"
#include "sintonia/transport/flags.h"

namespace {

constexpr const char* kHelp = R"(usage: sintonia-recorder --output DIR [options] [transport flags]

Records every loop's samples (or those given with --loops) into
DIR/<asset>/<loop>/<start_ns>_<n>.mcap, and answers dataset requests over DDS with a file in
--dataset-dir. SIGTERM/SIGINT closes the files cleanly; after a kill -9, `sintonia record recover`
repairs the last file (at most the open chunk is lost).

options:
  --output DIR            recordings root (required)
  --loops A/L[,A/L...]    record only these loops (default: every loop that publishes)
  --compression C         none, zstd (default) or lz4
  --rotate-mb N           start a new file after N MiB (default 512; 0 = never)
  --rotate-s N            start a new file after N seconds (default 3600; 0 = never)
  --chunk-flush-ms N      close a chunk open this long, bounding what a crash loses (default 1000)
  --sync inline|background|off   fdatasync per chunk (default background)
  --dataset-dir DIR       where dataset files go (default DIR/datasets)
  --id NAME               service id in heartbeats (default recorder)
)";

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
  std::vector<std::string> args(argv + 1, argv + argc);
  try {
    st::Config transport_config = st::parse_transport_flags(args);
    const auto flags = sd::parse_flags(args, {"--output", "--loops", "--compression", "--rotate-mb", "--rotate-s",
                                              "--chunk-flush-ms", "--sync", "--dataset-dir", "--id"});
    if (!flags) {
      std::cout << kHelp << st::kTransportFlagsHelp;
      return 0;
    }
    transport_config.participant_name = "sintonia-recorder";
    sr::NodeConfig config;
    config.vendor = std::string(st::to_string(transport_config.backend));
    for (const auto& [flag, value] : *flags) {
      if (flag == "--output") config.recorder.output_dir = value;
      else if (flag == "--loops") config.recorder.loops = split(value);
      else if (flag == "--compression") config.recorder.writer.compression = sr::mcap::parse_compression(value, "--compression");
      else if (flag == "--rotate-mb") config.recorder.rotate_bytes = static_cast<std::uint64_t>(parse_int(flag, value)) << 20;
      else if (flag == "--rotate-s") config.recorder.rotate_period_ns = parse_int(flag, value) * 1'000'000'000;
      else if (flag == "--chunk-flush-ms") config.recorder.chunk_flush_period_ns = parse_int(flag, value) * 1'000'000;
      else if (flag == "--sync") {
        if (value == "inline") config.sync = sr::SyncMode::kInline;
        else if (value == "background") config.sync = sr::SyncMode::kBackground;
        else if (value == "off") config.sync = sr::SyncMode::kOff;
        else throw std::invalid_argument("--sync must be inline, background or off (got '" + value + "')");
      } else if (flag == "--dataset-dir") config.dataset_dir = value;
      else config.service_id = value;
    }
    if (config.recorder.output_dir.empty()) throw std::invalid_argument("--output DIR is required (see --help)");
    config.recorder.validate();

    sd::install_stop_signals();
    auto transport = st::make_transport(transport_config);
    sr::RecorderNode node(*transport, config);
    std::cout << "sintonia-recorder: recording into " << config.recorder.output_dir << " (" << config.vendor
              << ", domain " << transport_config.domain_id << ")" << std::endl;
    while (!sd::stop_requested()) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    node.stop();
    std::cout << "sintonia-recorder: files closed" << std::endl;
    return 0;
  } catch (const st::TransportError& e) {
    sintonia::log::error(std::string("sintonia-recorder: ") + e.what());
    return 2;
  } catch (const std::invalid_argument& e) {
    sintonia::log::error(std::string("sintonia-recorder: ") + e.what());
    return 2;
  }
}
