// bench_recorder: sustained ingest across N streams (loops) into real MCAP files.
//
// For each compression it feeds `batches` rounds of one batch per stream (batch_size samples,
// seeded values), through Recorder::ingest on one thread, into files under DIR with fdatasync per
// chunk, then closes. It reports:
//   samples/s   samples ingested / wall time (ingest + close)
//   ingest/s    samples ingested / wall time of the ingest phase alone; close_s = time to close
//   cpu         process CPU time (user + system) / wall time, and CPU ns per sample
//   loss        expected - recorded (from the recorder's accounting, and by re-reading the files)
//   bytes       bytes on disk vs raw payload; raw payload = 56 bytes per sample (seq, step,
//               stamp_ns as 8-byte integers and reference, measurement, control, schedule as doubles)
// Usage: bench_recorder [--streams 100] [--batch 10] [--batches 1000] [--dir /tmp/...]
//                       [--compression none,zstd,lz4] [--sync inline|background|off] [--rate S] [--zstd-level L]
// --zstd-level L (1..19, default 1, the writer default).
// --rate S offers S samples/s (paced per round of one batch per stream) instead of as fast as
// possible: cpu% is then the CPU the recorder needs at that rate.
// --sync: fdatasync per chunk in the ingest thread, on a background thread (default, what the
// daemon uses), or not at all.
#include <sys/resource.h>
#include <time.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "sintonia/recorder/mcap_reader.h"
#include "sintonia/recorder/posix_file.h"
#include "sintonia/recorder/recorder.h"

using namespace sintonia::recorder;
namespace wire = sintonia::wire;

namespace {

double now_s(clockid_t c) {
  timespec t{};
  clock_gettime(c, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

struct Counter : mcap::RecordVisitor {
  std::uint64_t n = 0;
  void on_message(const mcap::MessageView&) override { ++n; }
};

}  // namespace

int main(int argc, char** argv) {
  int streams = 100;
  int batch = 10;
  int batches = 1000;
  double rate = 0;  // samples/s offered; 0 = as fast as possible
  int zstd_level = 1;
  SyncMode sync = SyncMode::kBackground;
  std::string dir = "/tmp/sintonia_bench_recorder";
  std::vector<std::string> comps = {"none", "zstd", "lz4"};
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--streams") streams = std::atoi(next().c_str());
    else if (a == "--batch") batch = std::atoi(next().c_str());
    else if (a == "--batches") batches = std::atoi(next().c_str());
    else if (a == "--dir") dir = next();
    else if (a == "--rate") rate = std::atof(next().c_str());
    else if (a == "--zstd-level") zstd_level = std::atoi(next().c_str());
    else if (a == "--sync") {
      const std::string m = next();
      if (m == "inline") sync = SyncMode::kInline;
      else if (m == "background") sync = SyncMode::kBackground;
      else if (m == "off") sync = SyncMode::kOff;
      else {
        std::fprintf(stderr, "--sync must be inline, background or off (got %s)\n", m.c_str());
        return 2;
      }
    }
    else if (a == "--compression") {
      comps.clear();
      std::string s = next();
      for (std::size_t p = 0; p <= s.size();) {
        const auto q = s.find(',', p);
        comps.push_back(s.substr(p, q == std::string::npos ? std::string::npos : q - p));
        if (q == std::string::npos) break;
        p = q + 1;
      }
    } else {
      std::fprintf(stderr, "unknown option %s\n", a.c_str());
      return 2;
    }
  }
  if (streams < 1 || batch < 1 || batches < 1) {
    std::fprintf(stderr, "--streams, --batch and --batches must be >= 1\n");
    return 2;
  }

  // Pre-built batches (the DDS side delivers them ready): only the recorder is timed.
  std::mt19937_64 rng(42);
  std::normal_distribution<double> noise(0.0, 0.01);
  std::vector<wire::SampleBatch> proto(static_cast<std::size_t>(streams));
  for (int s = 0; s < streams; ++s) {
    auto& b = proto[static_cast<std::size_t>(s)];
    b.asset_id = "asset" + std::to_string(s / 4);
    b.loop_id = "loop" + std::to_string(s % 4);
    b.ts_s = 0.001;
    b.gain_version = 1;
    for (int i = 0; i < batch; ++i) {
      // Plant-like signals: a step reference, a smooth response with sensor noise.
      const double r = 1.0;
      const double y = 1.0 - std::exp(-0.01 * i) + noise(rng);
      b.reference.push_back(r);
      b.measurement.push_back(y);
      b.control.push_back(2.0 * (r - y) + noise(rng));
      b.schedule.push_back(0.5);
    }
  }

  std::printf("bench_recorder: %d streams x %d batches x %d samples = %llu samples per run, offered %s, sync=%s\n",
              streams, batches, batch, static_cast<unsigned long long>(streams) * batches * batch,
              rate > 0 ? (std::to_string(static_cast<long long>(rate)) + " samples/s").c_str() : "as fast as possible",
              sync == SyncMode::kInline ? "inline fdatasync per chunk"
              : sync == SyncMode::kBackground ? "background fdatasync per chunk" : "off");
  std::printf("%-5s %12s %12s %8s %8s %10s %8s %12s %12s %7s %6s\n", "comp", "samples/s", "ingest/s", "close_s",
              "cpu%", "cpu_ns/smp", "loss", "disk_bytes", "raw_bytes", "ratio", "B/smp");
  for (const auto& c : comps) {
    std::filesystem::remove_all(dir);
    RecorderConfig cfg;
    cfg.output_dir = dir;
    cfg.writer.compression = mcap::parse_compression(c);
    cfg.writer.zstd_level = zstd_level;
    cfg.rotate_bytes = 0;
    PosixFileSystem pfs(sync);
    const std::uint64_t total = static_cast<std::uint64_t>(streams) * batches * batch;
    const double w0 = now_s(CLOCK_MONOTONIC);
    const double c0 = now_s(CLOCK_PROCESS_CPUTIME_ID);
    std::uint64_t recorded = 0, missing = 0, lost = 0;
    double w_ingest = 0;
    {
      Recorder rec(cfg, pfs);
      for (int k = 0; k < batches; ++k) {
        if (rate > 0) {
          // Pace: round k is due at k * streams * batch / rate seconds.
          const double due = w0 + static_cast<double>(k) * streams * batch / rate;
          const double wait = due - now_s(CLOCK_MONOTONIC);
          if (wait > 0) {
            const timespec t{static_cast<time_t>(wait), static_cast<long>((wait - std::floor(wait)) * 1e9)};
            nanosleep(&t, nullptr);
          }
        }
        for (int s = 0; s < streams; ++s) {
          auto& b = proto[static_cast<std::size_t>(s)];
          b.first_seq = static_cast<std::uint64_t>(k) * batch;
          b.first_step = static_cast<std::int64_t>(b.first_seq);
          b.first_stamp_ns = 1'700'000'000'000'000'000LL + static_cast<std::int64_t>(b.first_seq) * 1'000'000;
          const auto st = rec.ingest(b, b.first_stamp_ns);
          if (st.result != IngestResult::kRecorded) {
            std::fprintf(stderr, "ingest failed: %s\n", st.error.c_str());
            return 1;
          }
        }
      }
      w_ingest = now_s(CLOCK_MONOTONIC) - w0;
      rec.close();
      for (const auto& s : rec.status()) {
        recorded += s.samples_recorded;
        missing += s.samples_missing;
        lost += s.samples_lost_io;
      }
    }
    const double wall = now_s(CLOCK_MONOTONIC) - w0;
    const double cpu = now_s(CLOCK_PROCESS_CPUTIME_ID) - c0;
    // Re-read: every sample must be in the files.
    std::uint64_t disk = 0, in_files = 0;
    for (const auto& e : std::filesystem::recursive_directory_iterator(dir)) {
      if (!e.is_regular_file()) continue;
      disk += e.file_size();
      mcap::Bytes bytes;
      std::string err;
      if (!read_file(e.path(), bytes, err)) return 1;
      Counter cnt;
      const auto rep = mcap::scan_mcap(bytes, cnt);
      if (!rep.complete) {
        std::fprintf(stderr, "%s: %s\n", e.path().c_str(), rep.problem.c_str());
        return 1;
      }
      if (rep.statistics && rep.statistics->channel_message_counts.count(0) != 0) {
        in_files += rep.statistics->channel_message_counts.at(0);  // channel 0 is the samples channel
      }
    }
    const std::uint64_t loss = (total - recorded) + missing + lost + (total - in_files);
    const double raw = 56.0 * static_cast<double>(total);
    std::printf("%-5s %12.0f %12.0f %8.2f %7.0f%% %10.0f %8llu %12llu %12.0f %7.3f %6.1f\n",
                c.empty() ? "none" : c.c_str(), static_cast<double>(total) / wall,
                static_cast<double>(total) / w_ingest, wall - w_ingest, 100.0 * cpu / wall, 1e9 * cpu / static_cast<double>(total),
                static_cast<unsigned long long>(loss), static_cast<unsigned long long>(disk), raw,
                static_cast<double>(disk) / raw, static_cast<double>(disk) / static_cast<double>(total));
  }
  std::filesystem::remove_all(dir);
  return 0;
}
