// Sustained ingest of the recorder daemon over DDS: 100 loops publish SampleBatch streams to a
// sintonia-recorder process for a fixed time; the daemon's heartbeat counters say what it recorded
// and what it found missing. Prints samples/s with the loss, the recorder's CPU use (from
// /proc/<pid>/stat) and bytes on disk against the raw payload, per compression. The baseline in the
// same run is the same publisher into a sink that only counts (bench_transport's batch100 column).
//   bench_recorder_dds [--seconds S] [--loops N] [--batch B] [--vendor fast|cyclone] [--security DIR]
// --security DIR (sintonia-pki DIR add recorder bench): each compression also runs secured.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <cmath>
#include <map>
#include <sstream>
#include <mutex>
#include <thread>

#include "domain.h"
#include "process.h"
#include "security_flags.h"
#include "sintonia/transport/topics.h"

namespace st = sintonia::transport;
namespace sw = sintonia::wire;
namespace fs = std::filesystem;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

namespace {

double cpu_seconds(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::istringstream fields(text.substr(text.rfind(')') + 2));
  std::string f;
  for (int i = 3; i <= 13; ++i) fields >> f;  // fields 3..13
  long utime = 0, stime = 0;
  fields >> utime >> stime;
  return static_cast<double>(utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

std::uint64_t bytes_under(const fs::path& dir, const std::string& ext) {
  std::uint64_t total = 0;
  for (auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file() && e.path().extension() == ext) total += e.file_size();
  }
  return total;
}

struct Result {
  double published_per_s = 0, recorded_per_s = 0;
  std::uint64_t published = 0, recorded = 0, missing = 0;
  double cpu_pct = 0, bytes_per_sample = 0;
};

// `security`: the DDS Security directory (recorder and bench identities), "" for --insecure.
Result run(const std::string& recorder_bin, const std::string& vendor, const std::string& compression, int loops,
           std::size_t batch, double seconds, const std::string& security) {
  sintonia::testing::DomainLease lease;
  const fs::path dir = fs::temp_directory_path() / ("sintonia-bench-rec-" + std::to_string(getpid()));
  fs::remove_all(dir);
  const std::string partition = "bench-rec-" + std::to_string(getpid());
  std::vector<std::string> args{recorder_bin, "--output", dir.string(), "--vendor", vendor, "--domain",
                                std::to_string(lease.id()), "--partition", partition, "--compression",
                                compression, "--sync", "background", "--id", "bench-recorder"};
  for (auto& f : sintonia::testing::security_flags(security)) args.push_back(f);
  sintonia::testing::ChildProcess recorder(args);
  st::Config c;
  c.backend = st::parse_backend(vendor);
  c.domain_id = lease.id();
  c.partition = partition;
  c.identity = "bench";
  c.security_dir = security;
  c.insecure = security.empty();
  auto t = st::make_transport(c);
  std::mutex mutex;
  std::map<std::string, double> counters;
  st::Subscription<sw::Heartbeat> beats(*t, st::topics::heartbeats(), [&](const sw::Heartbeat& hb) {
    if (hb.service_id != "bench-recorder") return;
    std::lock_guard lock(mutex);
    for (auto& nv : hb.counters) counters[nv.name] = nv.value;
  });
  st::Writer<sw::SampleBatch> w(*t, st::topics::loop_samples());
  if (!w.wait_for_readers(1, 20s)) {
    std::fprintf(stderr, "recorder never matched: %s\n", recorder.err().c_str());
    return {};
  }
  std::this_thread::sleep_for(1s);
  std::vector<sw::SampleBatch> streams(static_cast<std::size_t>(loops));
  for (int i = 0; i < loops; ++i) {
    auto& b = streams[static_cast<std::size_t>(i)];
    b.asset_id = "asset-" + std::to_string(i / 4);
    b.loop_id = "loop-" + std::to_string(i % 4);
    b.ts_s = 0.001;
    b.gain_version = 1;
    b.first_stamp_ns = 1'700'000'000'000'000'000;
  }
  Result r;
  const double cpu0 = cpu_seconds(recorder.pid());
  const auto start = Clock::now();
  while (Clock::now() - start < std::chrono::duration<double>(seconds)) {
    for (auto& b : streams) {
      b.reference.resize(batch);
      b.measurement.resize(batch);
      b.control.resize(batch);
      b.schedule.resize(batch);
      for (std::size_t k = 0; k < batch; ++k) {
        const double x = static_cast<double>(b.first_seq + k);
        b.reference[k] = std::sin(0.001 * x);
        b.measurement[k] = 0.5 * b.reference[k];
        b.control[k] = 0.1 * x;
        b.schedule[k] = 0;
      }
      if (!w.write(b)) continue;  // back-pressure timed out: not published, not counted
      r.published += batch;
      b.first_seq += batch;
      b.first_step += static_cast<std::int64_t>(batch);
      b.first_stamp_ns += static_cast<std::int64_t>(batch) * 1'000'000;
    }
  }
  const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  // Wait until the recorder has recorded all of it (heartbeats once a second), at most 30 s.
  const auto deadline = Clock::now() + 30s;
  for (;;) {
    {
      std::lock_guard lock(mutex);
      if (counters["samples_recorded"] >= static_cast<double>(r.published) || Clock::now() > deadline) break;
    }
    std::this_thread::sleep_for(100ms);
  }
  const double drain = std::chrono::duration<double>(Clock::now() - start).count();
  const double cpu = cpu_seconds(recorder.pid()) - cpu0;
  recorder.stop(20s);
  {
    std::lock_guard lock(mutex);
    r.recorded = static_cast<std::uint64_t>(counters["samples_recorded"]);
    r.missing = static_cast<std::uint64_t>(counters["samples_missing"]);
  }
  r.published_per_s = static_cast<double>(r.published) / elapsed;
  r.recorded_per_s = static_cast<double>(r.recorded) / drain;
  r.cpu_pct = 100.0 * cpu / drain;
  r.bytes_per_sample = static_cast<double>(bytes_under(dir, ".mcap")) / static_cast<double>(std::max<std::uint64_t>(r.recorded, 1));
  fs::remove_all(dir);
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 5;
  int loops = 100;
  std::size_t batch = 100;
  std::string vendor = "cyclone", security;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i], value = argv[i + 1];
    if (flag == "--seconds") seconds = std::stod(value);
    else if (flag == "--loops") loops = std::stoi(value);
    else if (flag == "--batch") batch = std::stoul(value);
    else if (flag == "--vendor") vendor = value;
    else if (flag == "--security") security = value;
    else {
      std::fprintf(stderr, "usage: bench_recorder_dds [--seconds S] [--loops N] [--batch B] [--vendor V] [--security DIR]\n");
      return 2;
    }
  }
  std::printf("recorder daemon ingest over %s: %d loops, batches of %zu samples, %.0f s; raw payload 32 B/sample "
              "(4 doubles)\n", vendor.c_str(), loops, batch, seconds);
  std::printf("%-12s %14s %14s %12s %10s %8s %12s\n", "compression", "published/s", "recorded/s", "recorded",
              "missing", "cpu %", "disk B/smp");
  std::vector<std::string> runs{""};
  if (!security.empty()) runs.push_back(security);
  for (const std::string compression : {"none", "zstd", "lz4"}) for (const std::string& sec : runs) {
    const Result r = run(SINTONIA_RECORDER_BIN, vendor, compression, loops, batch, seconds, sec);
    std::printf("%-12s %14.0f %14.0f %12llu %10llu %8.1f %12.2f\n",
                (compression + (sec.empty() ? "" : " sec")).c_str(), r.published_per_s,
                r.recorded_per_s, static_cast<unsigned long long>(r.recorded), static_cast<unsigned long long>(r.missing),
                r.cpu_pct, r.bytes_per_sample);
    std::fflush(stdout);
  }
  return 0;
}
