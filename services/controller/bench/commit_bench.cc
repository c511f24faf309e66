// Cost of a durable commit (stage + commit, the gain file written with fsync and renamed), with and
// without the request record that makes a resent commit answer the same way after a restart
// (arg 1: every commit carries a request id; the file holds the last 256 of them).
//   controller_commit_bench
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>

#include "sintonia/controller/loop_host.h"

namespace sintonia::controller {
namespace {

HostedLoopConfig config() {
  HostedLoopConfig c;
  c.spec.loop_id = "bench.rate";
  c.spec.controller_class = ControllerClass::CTRL_PI;
  c.spec.ts_s = 0.0041;
  c.spec.gain_names = {"rho", "varrho"};
  c.spec.bounds = {{0.0, 1.0}, {0.0, 0.1}};
  c.spec.u_min = -1.0;
  c.spec.u_max = 1.0;
  c.initial_values = {0.1, 0.0};
  return c;
}

void BM_DurableCommit(benchmark::State& state) {
  const bool record = state.range(0) != 0;
  const auto dir = std::filesystem::temp_directory_path() / ("sintonia_commit_bench_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  {
    GainStore store(dir);
    LoopHost host(config(), &store);
    std::uint64_t v = 1, n = 0;
    for (auto _ : state) {
      wire::GainRequest stage;
      stage.req.requester = "bench";
      stage.asset_id = stage.gains.asset_id = "bench";
      stage.loop_id = stage.gains.loop_id = "rate";
      stage.action = wire::GainAction::GAIN_STAGE;
      stage.gains.values = {0.1 + 1e-6 * static_cast<double>(n % 1000), 0.0};
      stage.expected_version = v;
      const wire::GainReply s = host.handle_gain(stage, 0);
      wire::GainRequest commit = stage;
      commit.action = wire::GainAction::GAIN_COMMIT;
      commit.gains.version = s.staged_version;
      commit.gains.hash = s.staged_hash;
      if (record) commit.req.request_id = "bench-" + std::to_string(++n);
      const wire::GainReply c = host.handle_gain(commit, 0);
      if (c.rep.status != wire::ReplyStatus::STATUS_OK) state.SkipWithError(c.rep.reason.c_str());
      v = c.active_version;
    }
    state.counters["versions"] = static_cast<double>(v);
  }
  std::filesystem::remove_all(dir);
}
// The same number of commits for both: the file holds the whole history, so its size (and the
// cost of a commit) grows with every one.
BENCHMARK(BM_DurableCommit)->Arg(0)->Arg(1)->Iterations(2000)->Repetitions(3)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace sintonia::controller

BENCHMARK_MAIN();
