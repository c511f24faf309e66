// Dataset transfer over DDS (issue 18): a sintonia-recorder process records one experiment of N
// samples, then the bench asks for its dataset over DDS (DatasetClient: request, chunks, reply,
// checked) and, as the baseline in the same run, builds the same dataset from the recorder's files
// on the local disk (read + answer_dataset_request into memory, what the recorder itself does).
// Prints the median of 5 of each: seconds, MB/s of dataset file and samples/s.
//   bench_dataset_dds [--samples N] [--vendor fast|cyclone]
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <thread>

#include "domain.h"
#include "process.h"
#include "sintonia/recorder/dataset_client.h"
#include "sintonia/recorder/posix_file.h"
#include "sintonia/recorder/recording_reader.h"
#include "sintonia/transport/topics.h"

namespace st = sintonia::transport;
namespace sw = sintonia::wire;
namespace sr = sintonia::recorder;
namespace fs = std::filesystem;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

namespace {

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

sw::ExperimentEvent marker(sw::ExperimentPhase phase, std::int64_t step) {
  sw::ExperimentEvent e;
  e.asset_id = "bench";
  e.loop_id = "rate";
  e.experiment_id = "exp";
  e.phase = phase;
  e.step = step;
  e.stamp_ns = 1'700'000'000'000'000'000 + step * 1'000'000;
  return e;
}

int run(const std::string& vendor, std::uint64_t samples) {
  sintonia::testing::DomainLease lease;
  const fs::path dir = fs::temp_directory_path() / ("sintonia-bench-ds-" + std::to_string(getpid()));
  fs::remove_all(dir);
  const std::string partition = "bench-ds-" + std::to_string(getpid());
  sintonia::testing::ChildProcess recorder({SINTONIA_RECORDER_BIN, "--output", dir.string(), "--vendor", vendor,
                                            "--domain", std::to_string(lease.id()), "--partition", partition,
                                            "--sync", "background", "--insecure"});
  st::Config c;
  c.backend = st::parse_backend(vendor);
  c.domain_id = lease.id();
  c.partition = partition;
  c.identity = "bench";
  c.insecure = true;
  auto t = st::make_transport(c);
  st::Writer<sw::SampleBatch> w(*t, st::topics::loop_samples());
  st::Writer<sw::ExperimentEvent> events(*t, st::topics::experiment_events());
  sr::DatasetClient datasets(*t);
  if (!w.wait_for_readers(1, 20s) || !events.wait_for_readers(1, 20s) || !datasets.wait_for_service(20s)) {
    std::fprintf(stderr, "recorder never matched: %s\n", recorder.err().c_str());
    return 1;
  }
  std::this_thread::sleep_for(1s);
  constexpr std::size_t kBatch = 500;
  events.write(marker(sw::ExperimentPhase::EXPERIMENT_STARTED, 0));
  sw::SampleBatch b;
  b.asset_id = "bench";
  b.loop_id = "rate";
  b.ts_s = 0.001;
  b.gain_version = 1;
  b.experiment_id = "exp";
  b.first_stamp_ns = 1'700'000'000'000'000'000;
  for (std::uint64_t s = 0; s < samples; s += kBatch) {
    const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(kBatch, samples - s));
    b.reference.resize(n);
    b.measurement.resize(n);
    b.control.resize(n);
    b.schedule.assign(n, 0.0);
    for (std::size_t k = 0; k < n; ++k) {
      const double x = static_cast<double>(s + k);
      b.reference[k] = std::sin(0.001 * x);
      b.measurement[k] = 0.5 * b.reference[k];
      b.control[k] = 0.1 * x;
    }
    b.first_seq = s;
    b.first_step = static_cast<std::int64_t>(s);
    b.first_stamp_ns = 1'700'000'000'000'000'000 + static_cast<std::int64_t>(s) * 1'000'000;
    while (!w.write(b)) {}
  }
  events.write(marker(sw::ExperimentPhase::EXPERIMENT_FINISHED, static_cast<std::int64_t>(samples) - 1));
  std::vector<double> over_dds, local;
  std::uint64_t bytes = 0;
  for (int i = 0; i < 5; ++i) {
    sw::DatasetRequest r;
    r.req.request_id = "bench-" + std::to_string(i);
    r.asset_id = "bench";
    r.loop_id = "rate";
    r.experiment_id = "exp";
    r.wait_s = 30;
    std::string error;
    const auto start = Clock::now();
    const auto got = datasets.fetch(r, 120s, error);
    if (!got || got->reply.rep.status != sw::ReplyStatus::STATUS_OK || got->reply.received_samples != samples) {
      std::fprintf(stderr, "dataset over DDS failed: %s %s\n", error.c_str(), got ? got->reply.rep.reason.c_str() : "");
      return 1;
    }
    over_dds.push_back(seconds_since(start));
    bytes = got->file.size();
  }
  for (int i = 0; i < 5; ++i) {  // the same dataset from the recorder's files on this disk
    const auto start = Clock::now();
    std::vector<sr::mcap::Bytes> contents;
    for (const auto& e : fs::directory_iterator(dir / "bench" / "rate")) {
      contents.emplace_back();
      std::string error;
      if (!sr::read_file(e.path().string(), contents.back(), error)) {
        std::fprintf(stderr, "%s\n", error.c_str());
        return 1;
      }
    }
    std::vector<sr::mcap::ByteView> files(contents.begin(), contents.end());
    sr::MemorySink sink;
    const auto d = sr::answer_dataset_request(files, sr::DatasetRequest{"bench", "rate", "exp", 0, 0}, sink);
    if (!d.ok || sink.bytes().size() != bytes) {
      std::fprintf(stderr, "local dataset: %s (%zu bytes, DDS %llu)\n", d.error.c_str(), sink.bytes().size(),
                   static_cast<unsigned long long>(bytes));
      return 1;
    }
    local.push_back(seconds_since(start));
  }
  recorder.stop(20s);
  fs::remove_all(dir);
  const double mb = static_cast<double>(bytes) / 1e6;
  const auto row = [&](const char* what, double s) {
    std::printf("%-8s %-16s %9llu samples %8.2f MB %8.3f s %8.1f MB/s %10.0f samples/s\n", vendor.c_str(), what,
                static_cast<unsigned long long>(samples), mb, s, mb / s, static_cast<double>(samples) / s);
  };
  row("local read", median(local));
  row("over DDS", median(over_dds));
  std::printf("%-8s over DDS / local: %.2fx the time\n", vendor.c_str(), median(over_dds) / median(local));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::uint64_t samples = 200000;
  std::vector<std::string> vendors{"fast", "cyclone"};
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--samples") samples = std::stoull(argv[i + 1]);
    else if (flag == "--vendor") vendors = {argv[i + 1]};
    else {
      std::fprintf(stderr, "usage: bench_dataset_dds [--samples N] [--vendor fast|cyclone]\n");
      return 2;
    }
  }
  for (const auto& v : vendors) {
    if (int rc = run(v, samples); rc != 0) return rc;
  }
  return 0;
}
