#include "sintonia/tuner/journal_replay.h"

#include <map>

namespace sintonia::tuner {

std::vector<Recovery> replay_journal(const std::vector<JournalRecord>& records, std::uint64_t next_seq) {
  std::map<std::string, const JournalRecord*> last;
  std::vector<std::string> order;  // first appearance, so the output order is deterministic
  for (const auto& r : records) {
    if (!last.count(r.job_id)) order.push_back(r.job_id);
    last[r.job_id] = &r;
  }
  std::vector<Recovery> out;
  for (const auto& id : order) {
    const JournalRecord& r = *last.at(id);
    if (r.final) continue;
    Recovery rec;
    rec.job_id = id;
    rec.interrupted_phase = r.phase;
    rec.reason = "tuner restarted during " + phase_name(r.phase);
    if (!r.experiment_in_flight.empty())
      rec.actions.push_back(StopExperiment{id, r.asset_id, r.experiment_loop_id, r.experiment_in_flight, rec.reason});
    for (const auto& l : r.loops) {
      if (l.gain_command_in_flight) {
        wire::GainRequest g = gain_request(id, wire::GainAction::GAIN_DISCARD, r.asset_id, l.loop_id);
        g.expected_version = l.committed_version != 0 ? l.committed_version : l.pre_job_version;
        rec.actions.push_back(std::move(g));
      }
      if (l.committed_version != 0 || l.gain_command_in_flight) {
        // A commit whose reply was never seen may have been carried out: the rollback expects the
        // version it would have made (if it was not, the loop is still on its pre-job version and
        // the rollback is refused as stale).
        wire::GainRequest g = gain_request(id, wire::GainAction::GAIN_ROLLBACK, r.asset_id, l.loop_id);
        g.expected_version = l.committed_version != 0           ? l.committed_version
                             : l.commit_in_flight_version != 0 ? l.commit_in_flight_version
                                                               : l.pre_job_version;
        g.target_version = l.pre_job_version;
        g.req.request_id = id + "-recovery-" + l.loop_id;
        rec.actions.push_back(std::move(g));
      }
    }
    for (const auto& l : r.loops) {
      rec.actions.push_back(gain_request(id, wire::GainAction::GAIN_RELEASE, r.asset_id, l.loop_id));
    }
    JournalRecord fin = r;
    fin.seq = next_seq++;
    fin.phase = rec.final_phase;
    fin.final = true;
    fin.reason = rec.reason;
    fin.experiment_in_flight.clear();
    fin.experiment_loop_id.clear();
    for (auto& l : fin.loops) {
      l.gain_command_in_flight = false;
      l.committed_version = 0;
      l.commit_in_flight_version = 0;
    }
    rec.actions.push_back(WriteJournal{fin});
    wire::JobResult res;
    res.job_id = id;
    res.asset_id = r.asset_id;
    res.loop_id = r.loop_ids.empty() ? "" : r.loop_ids.front();
    res.final_phase = rec.final_phase;
    res.reason = rec.reason;
    rec.actions.push_back(PublishResult{res});
    out.push_back(std::move(rec));
  }
  return out;
}

}  // namespace sintonia::tuner
