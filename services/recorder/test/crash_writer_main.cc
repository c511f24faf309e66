// A recorder process for the crash test. Records two synthetic loops (quad/roll, ups/vout) into
// DIR with the real recorder and POSIX files (fdatasync per chunk), and reports on stdout, after
// every batch that closed a chunk, how many samples of each loop are durable:
//   durable quad/roll <n>
// After `chunks` chunks of quad/roll it prints "ready" and keeps recording, one batch per ms, so
// that the SIGKILL the test sends lands while a chunk is open. On SIGTERM it stops ingesting,
// closes every file cleanly (Recorder::close(): summary, indexes, footer), prints
//   closed quad/roll <samples recorded>
// per loop and exits 0: the shutdown path the daemon uses.
//   recorder_crash_writer DIR none|zstd|lz4 CHUNKS
#include <signal.h>
#include <time.h>

#include <csignal>

#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>

#include "sintonia/recorder/posix_file.h"
#include "sintonia/recorder/recorder.h"
#include "test_streams.h"

using namespace sintonia::recorder;

namespace {
volatile std::sig_atomic_t g_stop = 0;
void on_term(int) { g_stop = 1; }
}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: recorder_crash_writer DIR none|zstd|lz4 CHUNKS\n");
    return 2;
  }
  RecorderConfig cfg;
  cfg.output_dir = argv[1];
  cfg.writer.compression = mcap::parse_compression(argv[2]);
  cfg.writer.chunk_size_bytes = 16 * 1024;
  cfg.rotate_bytes = 0;
  cfg.rotate_period_ns = 0;
  const int chunks = std::atoi(argv[3]);
  struct sigaction sa {};
  sa.sa_handler = on_term;
  sigaction(SIGTERM, &sa, nullptr);
  PosixFileSystem fs(SyncMode::kInline);
  Recorder rec(cfg, fs);
  const testing::StreamGenerator roll("quad", "roll", 21, 10, 0.001);
  const testing::StreamGenerator vout("ups", "vout", 22, 7, 0.0002);
  std::map<std::string, std::uint64_t> durable;
  int roll_chunks = 0;
  bool ready = false;
  for (std::uint64_t b = 0; !g_stop; ++b) {
    const std::int64_t now = 1'700'000'000'000'000'000LL + static_cast<std::int64_t>(b) * 1'000'000;
    if (rec.ingest(roll.batch(b), now).result != IngestResult::kRecorded ||
        rec.ingest(vout.batch(b), now).result != IngestResult::kRecorded) {
      for (const auto& s : rec.status()) std::fprintf(stderr, "%s: %s\n", s.loop.c_str(), s.error.c_str());
      return 1;
    }
    for (const auto& s : rec.status()) {
      const std::uint64_t d = s.samples_recorded - s.samples_in_open_chunk;
      if (d != durable[s.loop]) {
        durable[s.loop] = d;
        std::printf("durable %s %llu\n", s.loop.c_str(), static_cast<unsigned long long>(d));
        if (s.loop == "quad/roll") ++roll_chunks;
      }
    }
    if (!ready && roll_chunks >= chunks) {
      for (const auto& s : rec.status()) {
        if (s.loop == "quad/roll" && s.samples_in_open_chunk > 0) {
          std::printf("ready\n");
          ready = true;
        }
      }
    }
    std::fflush(stdout);
    if (ready) {
      const timespec ms{0, 1'000'000};
      nanosleep(&ms, nullptr);
    }
  }
  rec.close();
  for (const auto& s : rec.status()) {
    std::printf("closed %s %llu\n", s.loop.c_str(), static_cast<unsigned long long>(s.samples_recorded));
  }
  std::fflush(stdout);
  return 0;
}
