#include "sintonia/campaign/campaign.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>

#include "sintonia/gain_text/gain_text.h"
#include "sintonia/text/text.h"
#include "sintonia/tuner/tune_args.h"

namespace sintonia::tuner::campaign {
namespace {

constexpr Outcome kOutcomes[] = {Outcome::kNotStarted, Outcome::kDone, Outcome::kFailed, Outcome::kRolledBack};

std::optional<Outcome> outcome_of(const std::string& s) {
  for (const Outcome o : kOutcomes)
    if (to_string(o) == s) return o;
  return std::nullopt;
}

// Checked first: a float converted to an int out of its range is undefined.
int int_at(const json::Json& j, const char* key, int lo, int hi) {
  const json::Json& v = j.at(key);
  if (!v.is_number_integer() || v.get<std::int64_t>() < lo || v.get<std::int64_t>() > hi)
    throw std::invalid_argument(std::string(key) + " must be an integer in [" + std::to_string(lo) + ", " +
                                std::to_string(hi) + "]");
  return static_cast<int>(v.get<std::int64_t>());
}

std::string join(const std::vector<std::string>& v, const std::string& sep) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : sep) + s;
  return out;
}

std::optional<double> figure(const wire::JobResult& r, const std::string& name) {
  for (const auto& f : r.figures)
    if (f.name == name) return f.value;
  return std::nullopt;
}

bool started(const AssetRecord& r) { return !r.result.job_id.empty(); }

// A phase the tuner reported as final; "" for a job that gave no result.
std::string final_phase_text(const wire::JobResult& r) { return cli::is_final(r.final_phase) ? cli::phase_text(r.final_phase) : ""; }

// The report's fields of one asset (report.json's "assets" entries).
json::Json asset_json(const AssetRecord& a) {
  const bool ran = started(a);
  json::Json j = {{"asset", a.asset}, {"wave", a.wave}, {"outcome", to_string(a.outcome)},
                  {"from_journal", a.from_journal}};
  if (!ran) return j;
  const json::Json r = json::Json::parse(cli::result_json(a.result));
  j["job_id"] = r["job_id"];
  j["final_phase"] = final_phase_text(a.result);
  j["reason"] = r["reason"];
  j["old_gains"] = r["old_gains"];
  j["new_gains"] = r["new_gains"];
  j["jmr_before"] = r["jmr_before"];
  j["jmr_after"] = r["jmr_after"];
  j["report_path"] = r["report_path"];
  j["rollback"] = a.rollback;
  return j;
}

std::string gains_cell(const wire::GainSet& g) {
  if (g.version == 0) return "";
  return "v" + std::to_string(g.version) + (g.values.empty() ? "" : " " + gain_text::gains_text(g));
}

std::string num_cell(double v) { return std::isfinite(v) ? text::num(v, 4) : ""; }

// A table cell: '|' and line breaks would break the row.
std::string cell(std::string s) {
  std::string out;
  for (const char c : s) {
    if (c == '|') out += "\\|";
    else if (c == '\n') out += ' ';
    else out += c;
  }
  return out;
}

}  // namespace

std::string to_string(Outcome o) {
  switch (o) {
    case Outcome::kNotStarted: return "NOT_STARTED";
    case Outcome::kDone: return "DONE";
    case Outcome::kFailed: return "FAILED";
    case Outcome::kRolledBack: return "ROLLED_BACK";
  }
  return "?";
}

std::string journal_line(const AssetRecord& r) {
  const json::Json j = {{"asset", r.asset},       {"wave", r.wave},
                        {"outcome", to_string(r.outcome)}, {"attempt", r.attempt},
                        {"rollback", r.rollback}, {"result", json::Json::parse(cli::result_json(r.result))}};
  return json::dump(j) + "\n";
}

Journal parse_journal(const std::string& text) {
  Journal out;
  std::size_t pos = 0;
  for (int line = 1; pos < text.size(); ++line) {
    const std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) break;  // a torn last write
    const std::string where = "LINE " + std::to_string(line) + ": ";
    json::Json j;
    try {
      j = json::Json::parse(text.substr(pos, end - pos));
    } catch (const json::Json::exception&) {
      throw std::invalid_argument(where + "not a JSON object");
    }
    AssetRecord r;
    try {
      r.asset = j.at("asset").get<std::string>();
      r.wave = int_at(j, "wave", -1, 1000000);
      r.attempt = int_at(j, "attempt", 0, 1000000);
      r.rollback = j.at("rollback").get<std::string>();
      const auto outcome = outcome_of(j.at("outcome").get<std::string>());
      if (!outcome || *outcome == Outcome::kNotStarted)
        throw std::invalid_argument("outcome must be DONE, FAILED or ROLLED_BACK");
      r.outcome = *outcome;
      r.result = cli::result_from_json(j.at("result"));
    } catch (const json::Json::exception& e) {
      throw std::invalid_argument(where + e.what());
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(where + e.what());
    }
    if (r.asset.empty()) throw std::invalid_argument(where + "no asset");
    if (r.result.asset_id != r.asset)
      throw std::invalid_argument(where + "the result is of asset '" + r.result.asset_id + "', the line of '" + r.asset + "'");
    out.records.push_back(std::move(r));
    pos = end + 1;
    out.valid_bytes = pos;
  }
  return out;
}

Campaign::Campaign(Settings settings, const Journal& journal) : settings_(std::move(settings)) {
  const Settings& s = settings_;
  if (s.assets.empty()) throw std::invalid_argument("--assets: no asset to tune");
  std::set<std::string> seen;
  for (const auto& a : s.assets) {
    if (a.empty()) throw std::invalid_argument("--assets: an empty asset id");
    if (!seen.insert(a).second) throw std::invalid_argument("--assets: asset '" + a + "' given twice");
  }
  if (s.wave_size < 1) throw std::invalid_argument("--wave-size must be >= 1 (got " + std::to_string(s.wave_size) + ")");
  if (s.failure_budget < 0)
    throw std::invalid_argument("--failure-budget must be >= 0 (got " + std::to_string(s.failure_budget) + ")");
  if (settings_.canary.empty()) settings_.canary = s.assets.front();
  if (!seen.count(s.canary)) throw std::invalid_argument("--canary '" + s.canary + "' is not one of the campaign's assets");

  for (const auto& a : s.assets) records_.push_back(AssetRecord{a, -1, Outcome::kNotStarted, false, 0, {}, ""});
  // The last line of an asset is its state; every line is one more attempt.
  for (const AssetRecord& j : journal.records) {
    if (!seen.count(j.asset)) continue;
    AssetRecord& r = record(j.asset);
    r = j;
    r.from_journal = true;
  }
  for (AssetRecord& r : records_) {
    if (r.outcome == Outcome::kDone) continue;
    const int attempts = r.attempt;
    r = AssetRecord{r.asset, -1, Outcome::kNotStarted, false, attempts, {}, ""};
  }
  int index = 0;
  if (record(s.canary).outcome != Outcome::kDone) waves_.push_back(Wave{index++, true, {s.canary}});
  Wave w{index, false, {}};
  for (const auto& a : s.assets) {
    if (a == s.canary || record(a).outcome == Outcome::kDone) continue;
    w.assets.push_back(a);
    if (static_cast<int>(w.assets.size()) == s.wave_size) {
      waves_.push_back(w);
      w = Wave{++index, false, {}};
    }
  }
  if (!w.assets.empty()) waves_.push_back(w);
}

AssetRecord& Campaign::record(const std::string& asset) {
  const auto it = std::find_if(records_.begin(), records_.end(), [&](const AssetRecord& r) { return r.asset == asset; });
  if (it == records_.end()) throw std::logic_error("campaign: no asset '" + asset + "'");
  return *it;
}

std::string Campaign::start(const std::string& asset, int wave) {
  AssetRecord& r = record(asset);
  r.wave = wave;
  ++r.attempt;
  r.result = {};
  r.result.asset_id = asset;
  r.result.job_id = settings_.id + "-" + asset + "-" + std::to_string(r.attempt);
  r.result.jmr_before = r.result.jmr_after = r.result.jmr_predicted = r.result.jvr = r.result.condition_number =
      std::numeric_limits<double>::quiet_NaN();
  asset_of_job_[r.result.job_id] = asset;
  return r.result.job_id;
}

std::string Campaign::finish(const wire::JobResult& result) {
  const auto it = asset_of_job_.find(result.job_id);
  if (it == asset_of_job_.end()) throw std::logic_error("campaign: job '" + result.job_id + "' was not started");
  AssetRecord& r = record(it->second);
  r.result = result;
  r.outcome = result.final_phase == wire::JobPhase::PHASE_DONE ? Outcome::kDone : Outcome::kFailed;
  if (r.outcome == Outcome::kFailed) ++failures_;
  return journal_line(r);
}

void Campaign::timed_out(const std::string& asset, const std::string& reason) {
  AssetRecord& r = record(asset);
  r.outcome = Outcome::kFailed;
  r.result.reason = reason;
  ++failures_;
  timed_out_ = true;
}

Verdict Campaign::end_wave(const Wave& wave) {
  Verdict v;
  if (failures_ <= settings_.failure_budget && !timed_out_) return v;
  v.stop = true;
  std::vector<std::string> failed;
  for (const auto& r : records_)
    if (r.outcome == Outcome::kFailed) failed.push_back(r.asset);
  if (timed_out_) {
    v.why = "a job of wave " + std::to_string(wave.index) + " gave no result in time";
  } else {
    v.why = "failure budget spent in wave " + std::to_string(wave.index) + (wave.canary ? " (the canary)" : "") + ": " +
            std::to_string(failures_) + " failed (" + join(failed, ", ") + "), budget " +
            std::to_string(settings_.failure_budget);
    if (settings_.rollback_failing_wave)
      for (const auto& a : wave.assets)
        if (record(a).outcome == Outcome::kDone) v.roll_back.push_back(a);
  }
  stopped_ = v.why;
  return v;
}

std::vector<RollbackStep> Campaign::rollback_steps(const std::string& asset,
                                                   const std::map<std::string, wire::GainSet>& pre_campaign,
                                                   std::vector<std::string>& problems) const {
  const auto it = std::find_if(records_.begin(), records_.end(), [&](const AssetRecord& r) { return r.asset == asset; });
  std::vector<RollbackStep> out;
  if (it == records_.end()) return out;
  for (const auto& loop : settings_.loops) {
    const auto committed = figure(it->result, loop + ".committed");
    if (!committed || *committed != 1.0) continue;
    const auto version = figure(it->result, loop + ".active_version");
    const auto pre = pre_campaign.find(asset + "/" + loop);
    if (pre == pre_campaign.end() || !version) {
      problems.push_back(asset + "/" + loop + ": no gain state from before the campaign");
      continue;
    }
    out.push_back(RollbackStep{asset, loop, static_cast<std::uint64_t>(*version), pre->second.version});
  }
  return out;
}

std::string Campaign::rolled_back(const std::string& asset, bool ok, const std::string& note) {
  AssetRecord& r = record(asset);
  if (ok) r.outcome = Outcome::kRolledBack;
  r.rollback = note;
  return journal_line(r);
}

int exit_code(const Campaign& c) {
  if (c.had_timeout()) return 3;
  for (const auto& r : c.records())
    if (r.outcome != Outcome::kDone) return 1;
  return 0;
}

json::Json report_json(const Campaign& c) {
  const Settings& s = c.settings();
  json::Json assets = json::Json::array();
  for (const auto& r : c.records()) assets.push_back(asset_json(r));
  return {{"campaign", s.id},
          {"canary", s.canary},
          {"wave_size", s.wave_size},
          {"failure_budget", s.failure_budget},
          {"rollback_failing_wave", s.rollback_failing_wave},
          {"failures", c.failures()},
          {"stopped", c.stopped()},
          {"exit_code", exit_code(c)},
          {"assets", std::move(assets)}};
}

std::string report_markdown(const Campaign& c) {
  const Settings& s = c.settings();
  std::ostringstream o;
  o << "# Campaign " << s.id << "\n\n";
  o << "Canary " << s.canary << ", waves of " << s.wave_size << ", failure budget " << s.failure_budget
    << (s.rollback_failing_wave ? ", the failing wave rolled back" : "") << ".\n\n";
  o << (c.stopped().empty() ? "Every wave ran" : "Stopped: " + c.stopped()) << "; " << c.failures()
    << (c.failures() == 1 ? " failure" : " failures") << ".\n\n";
  o << "| asset | wave | outcome | final phase | reason | gains before | gains after | J before | J after | "
       "report | rollback |\n";
  o << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : c.records()) {
    const bool ran = started(r);
    o << "| " << cell(r.asset) << " | " << (r.wave < 0 ? "" : std::to_string(r.wave)) << " | " << to_string(r.outcome)
      << (r.from_journal ? " (journal)" : "") << " | " << final_phase_text(r.result) << " | "
      << cell(r.result.reason) << " | " << cell(gains_cell(r.result.old_gains)) << " | "
      << cell(gains_cell(r.result.new_gains)) << " | " << (ran ? num_cell(r.result.jmr_before) : "") << " | "
      << (ran ? num_cell(r.result.jmr_after) : "") << " | " << cell(r.result.report_path) << " | "
      << cell(r.rollback) << " |\n";
  }
  return o.str();
}

}  // namespace sintonia::tuner::campaign
