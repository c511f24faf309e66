#include "seeds.h"

#include "sintonia/controller/gain_store.h"
#include "sintonia/recorder/byte_sink.h"
#include "sintonia/recorder/loop_file.h"
#include "sintonia/tuner/journal_file.h"

namespace sintonia::fuzz {

std::string small_recording(recorder::mcap::Compression compression) {
  recorder::MemorySink sink;
  {
    recorder::mcap::WriterOptions o;
    o.compression = compression;
    o.chunk_size_bytes = 1024;  // several chunks, so the indexes have something to point at
    o.sync_each_chunk = false;
    recorder::LoopFile file(sink, "quad", "rate", o);
    wire::ExperimentEvent e{"quad", "rate", "e1", wire::ExperimentPhase::EXPERIMENT_STARTED, 5, 5'000'000, ""};
    for (std::uint64_t k = 0; k < 40; ++k) {
      if (k == 5) file.write_experiment(e);
      if (k == 20) continue;  // a lost sample
      recorder::SampleRow r;
      r.seq = k;
      r.step = static_cast<std::int64_t>(k);
      r.stamp_ns = static_cast<std::int64_t>(k) * 1'000'000;
      r.ts_s = 0.001;
      r.gain_version = 1;
      r.experiment_id = k >= 5 && k < 30 ? "e1" : "";
      r.reference = 0.1 * static_cast<double>(k % 7);
      r.measurement = 0.05 * static_cast<double>(k);
      r.control = -0.01 * static_cast<double>(k);
      file.write_sample(r);
    }
    e.phase = wire::ExperimentPhase::EXPERIMENT_FINISHED;
    e.step = 30;
    e.stamp_ns = 30'000'000;
    file.write_experiment(e);
    file.write_gain_commit({"quad", "rate", 2, "00112233aabbccdd", {0.2}, 35, 35'000'000});
    file.writer().close();
  }
  const auto& b = sink.bytes();
  return std::string(b.begin(), b.end());
}

std::string small_journal() {
  std::string out;
  std::uint64_t seq = 0;
  auto rec = [&](const std::string& job, wire::JobPhase p, const std::string& exp, std::uint64_t committed,
                 bool in_flight, bool fin) {
    tuner::JournalRecord r;
    r.seq = ++seq;
    r.job_id = job;
    r.requester = "op";
    r.request_id = "req-" + job;
    r.asset_id = "quad";
    r.recipe = "generic";
    r.loop_ids = {"rate"};
    r.policy = wire::ApplyPolicy::APPLY_GUARDED_TRIAL;
    r.phase = p;
    r.loops = {{"rate", 1, committed, in_flight, in_flight ? 2u : 0u}};
    r.experiment_in_flight = exp;
    r.experiment_loop_id = exp.empty() ? "" : "rate";
    r.final = fin;
    out += tuner::encode_journal_record(r);
  };
  using P = wire::JobPhase;
  rec("j1", P::PHASE_QUEUED, "", 0, false, false);
  rec("j1", P::PHASE_EXPERIMENT, "j1-s0-1", 0, false, false);
  rec("j2", P::PHASE_QUEUED, "", 0, false, false);
  rec("j1", P::PHASE_COMMITTING, "", 0, true, false);
  rec("j2", P::PHASE_EXPERIMENT, "j2-s0-1", 0, false, false);
  rec("j1", P::PHASE_GUARDED_TRIAL, "j1-s0-guard-2", 2, false, false);
  rec("j1", P::PHASE_DONE, "", 2, false, true);
  return out;
}

std::string small_gain_store() {
  controller::GainHistory h;
  h.loop_id = "velocity";
  h.controller_class = controller::ControllerClass::CTRL_PI;
  for (std::uint64_t v = 1; v <= 3; ++v) {
    controller::GainVersion g;
    g.loop_id = h.loop_id;
    g.controller_class = h.controller_class;
    g.names = {"rho", "varrho"};
    g.values = {0.18 + 0.01 * static_cast<double>(v), -0.002 * static_cast<double>(v)};
    g.version = v;
    g.rollback_of = v == 3 ? 1 : 0;
    g.hash = controller::gain_set_hash(g);
    h.sets.push_back(g);
  }
  h.active_version = 3;
  h.answered = {{"req-7", 3}};
  return controller::encode_history(h);
}

}  // namespace sintonia::fuzz
