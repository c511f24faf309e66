// sintonia-campaign: `sintonia campaign`, one recipe over a set of assets through the tuner daemon.
// A thin shell over sintonia/campaign/campaign.h, which decides everything: this file sends each
// wave's TuningRequests, collects their JobResults, sends the rollbacks to the gains service, and
// writes the journal (one fsync'd line per finished job) and the report.
// Exit codes: 0 every asset done; 1 a failure; 2 usage (or a bad journal, fleet file, report
// directory, transport setting); 3 no tuner, or a job without reply or result in time.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "sintonia/campaign/campaign_args.h"
#include "sintonia/json/json.h"
#include "sintonia/text/text.h"
#include "sintonia/text/wall_clock.h"
#include "sintonia/transport/flags.h"
#include "sintonia/transport/request_reply.h"
#include "sintonia/transport/topics.h"

namespace {

namespace st = sintonia::transport;
namespace wire = sintonia::wire;
namespace cli = sintonia::tuner::cli;
namespace cp = sintonia::tuner::campaign;
using namespace std::chrono_literals;
using sintonia::text::wall_ns;

constexpr auto kReplyWait = 15s;

std::chrono::milliseconds to_ms(double s) { return std::chrono::milliseconds(static_cast<long long>(s * 1000.0)); }

// The journal: appends whole lines, each made durable before the next job is counted.
class JournalFile {
 public:
  // Cuts a torn last line (valid_bytes) and opens for appending. Throws std::invalid_argument.
  JournalFile(const std::string& path, std::size_t valid_bytes) : path_(path) {
    fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (fd_ < 0) throw std::invalid_argument("--journal " + path + ": cannot open: " + std::strerror(errno));
    struct stat info {};
    if (::fstat(fd_, &info) == 0 && static_cast<std::size_t>(info.st_size) > valid_bytes &&
        (::ftruncate(fd_, static_cast<off_t>(valid_bytes)) != 0 || ::fsync(fd_) != 0)) {
      ::close(fd_);
      throw std::invalid_argument("--journal " + path + ": cannot cut its torn last line: " + std::strerror(errno));
    }
  }
  ~JournalFile() { ::close(fd_); }
  JournalFile(const JournalFile&) = delete;
  JournalFile& operator=(const JournalFile&) = delete;
  // Throws std::runtime_error.
  void append(const std::string& line) {
    std::size_t done = 0;
    while (done < line.size()) {
      const ssize_t n = ::write(fd_, line.data() + done, line.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) throw std::runtime_error("--journal " + path_ + ": cannot write: " + std::strerror(errno));
      done += static_cast<std::size_t>(n);
    }
    if (::fsync(fd_) != 0) throw std::runtime_error("--journal " + path_ + ": cannot fsync: " + std::strerror(errno));
  }

 private:
  std::string path_;
  int fd_ = -1;
};

// The latest GainState per "<asset>/<loop>" and the JobResult per job.
class Watch {
 public:
  explicit Watch(st::Transport& t)
      : states_(t, st::topics::gain_state(),
                [this](const wire::GainState& g) {
                  std::lock_guard lock(mutex_);
                  gains_[g.asset_id + "/" + g.loop_id] = g.active;
                }),
        results_(t, st::topics::job_results(), [this](const wire::JobResult& r) {
          std::lock_guard lock(mutex_);
          results_of_[r.job_id] = r;
        }) {}
  std::map<std::string, wire::GainSet> gains() {
    std::lock_guard lock(mutex_);
    return gains_;
  }
  std::optional<wire::JobResult> result(const std::string& job) {
    std::lock_guard lock(mutex_);
    const auto it = results_of_.find(job);
    if (it == results_of_.end()) return std::nullopt;
    return it->second;
  }

 private:
  std::mutex mutex_;
  std::map<std::string, wire::GainSet> gains_;
  std::map<std::string, wire::JobResult> results_of_;
  st::Subscription<wire::GainState> states_;
  st::Subscription<wire::JobResult> results_;
};

std::string line_of(const cp::AssetRecord& r) {
  return r.asset + " " + cp::to_string(r.outcome) + (r.result.reason.empty() ? "" : ": " + r.result.reason);
}

// Sends one wave's requests and collects its results into the campaign and the journal.
void run_wave(cp::Campaign& c, const cp::Wave& wave, const cli::TuneArgs& recipe, Watch& watch,
              st::Requester<wire::TuningRequest, wire::TuningReply>& tuning, JournalFile* journal) {
  const auto record_of = [&c](const std::string& asset) -> const cp::AssetRecord& {
    for (const auto& r : c.records())
      if (r.asset == asset) return r;
    throw std::logic_error("no asset " + asset);
  };
  const auto finish = [&](const std::string& asset, const wire::JobResult& r) {
    const std::string line = c.finish(r);
    if (journal) journal->append(line);
    std::cerr << "  " << line_of(record_of(asset)) << "\n";
  };
  std::cerr << "wave " << wave.index << (wave.canary ? " (canary)" : "") << ":";
  for (const auto& a : wave.assets) std::cerr << " " << a;
  std::cerr << "\n";
  std::map<std::string, std::string> pending;  // job -> asset
  for (const auto& asset : wave.assets) {
    wire::TuningRequest req = recipe.request;
    req.asset_id = asset;
    req.job_id = c.start(asset, wave.index);
    req.req.request_id = req.job_id + "-" + std::to_string(wall_ns());
    req.req.sent_ns = wall_ns();
    const auto reply = tuning.call(req, kReplyWait);
    if (!reply) {
      c.timed_out(asset, "no TuningReply within 15 s");
      std::cerr << "  " << line_of(record_of(asset)) << "\n";
    } else if (reply->rep.status != wire::ReplyStatus::STATUS_OK) {
      wire::JobResult rejected;
      rejected.job_id = req.job_id;
      rejected.asset_id = asset;
      rejected.final_phase = wire::JobPhase::PHASE_FAILED;
      rejected.reason = "rejected (" + cli::status_text(reply->rep.status) + "): " + reply->rep.reason;
      finish(asset, rejected);
    } else {
      pending[req.job_id] = asset;
    }
  }
  const auto deadline = std::chrono::steady_clock::now() + to_ms(recipe.wait_s);
  while (!pending.empty() && std::chrono::steady_clock::now() < deadline) {
    for (auto it = pending.begin(); it != pending.end();) {
      if (auto r = watch.result(it->first)) {
        finish(it->second, *r);
        it = pending.erase(it);
      } else {
        ++it;
      }
    }
    std::this_thread::sleep_for(50ms);
  }
  for (const auto& [job, asset] : pending) {
    c.timed_out(asset, "no JobResult within " + sintonia::text::num(recipe.wait_s) +
                           " s (the job may still run: sintonia watch " + job + ")");
    std::cerr << "  " << line_of(record_of(asset)) << "\n";
  }
}

// Rolls the DONE assets of the failing wave back to their pre-campaign gain versions.
void roll_back(cp::Campaign& c, const std::vector<std::string>& assets, const std::map<std::string, wire::GainSet>& pre,
               st::Transport& t, JournalFile* journal) {
  st::Requester<wire::GainRequest, wire::GainReply> gains(t, st::topics::kServiceGains);
  const bool service = gains.wait_for_service(kReplyWait);
  for (const auto& asset : assets) {
    std::vector<std::string> notes;
    const auto steps = c.rollback_steps(asset, pre, notes);
    if (steps.empty() && notes.empty()) continue;  // its job committed nothing (--policy log, approve)
    bool ok = notes.empty();
    for (const cp::RollbackStep& s : steps) {
      const std::string what = s.loop + " v" + std::to_string(s.expected_version) + " -> values of v" +
                               std::to_string(s.target_version);
      std::optional<wire::GainReply> reply;
      if (service) {
        wire::GainRequest req;
        req.req.request_id = "campaign-" + c.settings().id + "-rollback-" + asset + "-" + s.loop + "-" +
                             std::to_string(wall_ns());
        req.req.sent_ns = wall_ns();
        req.asset_id = req.gains.asset_id = asset;
        req.loop_id = req.gains.loop_id = s.loop;
        req.action = wire::GainAction::GAIN_ROLLBACK;
        req.expected_version = s.expected_version;
        req.target_version = s.target_version;
        reply = gains.call(req, kReplyWait);
      }
      if (!reply) {
        ok = false;
        notes.push_back(what + ": no reply from the gains service");
      } else if (reply->rep.status != wire::ReplyStatus::STATUS_OK) {
        ok = false;
        notes.push_back(what + ": " + cli::status_text(reply->rep.status) + " " + reply->rep.reason);
      } else {
        notes.push_back(what + " (now v" + std::to_string(reply->active_version) + ")");
      }
    }
    std::string note;
    for (const auto& n : notes) note += (note.empty() ? "" : "; ") + n;
    const std::string line = c.rolled_back(asset, ok, note);
    if (journal) journal->append(line);
    std::cerr << "  rollback " << asset << (ok ? "" : " FAILED") << ": " << note << "\n";
  }
}

void write_file(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::trunc);
  f << text;
  if (!f.flush()) throw std::runtime_error("cannot write " + path);
}

// The campaign, once a tuner answers; its exit code.
int run(const cp::CampaignArgs& a, cp::Campaign& c, st::Transport& t, Watch& watch,
        st::Requester<wire::TuningRequest, wire::TuningReply>& tuning, JournalFile* journal) {
  // The versions a rollback returns to: every loop's, live before the first job.
  std::set<std::string> keys;
  for (const auto& w : c.waves())
    for (const auto& asset : w.assets)
      for (const auto& loop : c.settings().loops) keys.insert(asset + "/" + loop);
  st::wait_until([&] {
    const auto g = watch.gains();
    for (const auto& k : keys)
      if (!g.count(k)) return false;
    return true;
  }, to_ms(a.tune.discovery_s));
  const std::map<std::string, wire::GainSet> pre = watch.gains();
  for (const auto& k : keys)
    if (!pre.count(k)) std::cerr << "sintonia campaign: warning: no GainState of " << k << " yet\n";

  for (const cp::AssetRecord& r : c.records())
    if (r.from_journal) std::cerr << "skipped " << r.asset << ": DONE in the journal (job " << r.result.job_id << ")\n";
  for (const cp::Wave& wave : c.waves()) {
    run_wave(c, wave, a.tune, watch, tuning, journal);
    const cp::Verdict v = c.end_wave(wave);
    if (!v.stop) continue;
    std::cerr << "stopped: " << v.why << "\n";
    if (!v.roll_back.empty()) roll_back(c, v.roll_back, pre, t, journal);
    break;
  }
  return cp::exit_code(c);
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string> args(argv + 1, argv + argc);
  st::Config tconfig;
  cp::CampaignArgs a;
  std::optional<cp::Campaign> campaign;
  std::optional<JournalFile> journal;
  std::size_t journal_valid_bytes = 0;  // of the journal read: a torn last line is cut there
  try {
    const std::string id = "campaign-" + std::to_string(wall_ns() / 1000000) + "-" + std::to_string(getpid());
    a = cp::parse_campaign_args(args, id, [&tconfig](CLI::App& app) { st::add_transport_flags(app, tconfig); });
    if (a.help) {
      std::cout << *a.help;
      return 0;
    }
    cp::Journal earlier;
    if (!a.journal_path.empty() && std::filesystem::exists(a.journal_path)) {
      std::ifstream f(a.journal_path, std::ios::binary);
      std::stringstream text;
      text << f.rdbuf();
      if (!f) throw std::invalid_argument("--journal " + a.journal_path + ": cannot read");
      try {
        earlier = cp::parse_journal(text.str());
        journal_valid_bytes = earlier.valid_bytes;
      } catch (const std::invalid_argument& e) {
        throw std::invalid_argument("--journal " + a.journal_path + ": " + e.what());
      }
    }
    campaign.emplace(a.settings, earlier);
  } catch (const std::exception& e) {
    std::cerr << "sintonia campaign: " << e.what() << " (see sintonia campaign --help)\n";
    return 2;
  }
  int code = 0;
  try {
    tconfig.participant_name = "sintonia-campaign";
    auto transport = st::make_transport(tconfig);
    Watch watch(*transport);
    st::Requester<wire::TuningRequest, wire::TuningReply> tuning(*transport, st::topics::kServiceTuning);
    if (!tuning.wait_for_service(to_ms(a.tune.discovery_s))) {
      std::cerr << "sintonia campaign: no tuner answers on this domain and partition ("
                << sintonia::text::num(a.tune.discovery_s) << " s; --discovery-s waits longer)\n";
      return 3;
    }
    // Only now, with a tuner to run it: a campaign that cannot start leaves no file behind.
    try {
      if (!a.report_dir.empty()) {
        std::error_code ec;
        std::filesystem::create_directories(a.report_dir, ec);
        if (ec) throw std::invalid_argument("--report " + a.report_dir + ": cannot create: " + ec.message());
      }
      if (!a.journal_path.empty()) journal.emplace(a.journal_path, journal_valid_bytes);
    } catch (const std::invalid_argument& e) {
      std::cerr << "sintonia campaign: " << e.what() << "\n";
      return 2;
    }
    code = run(a, *campaign, *transport, watch, tuning, journal ? &*journal : nullptr);
  } catch (const st::TransportError& e) {
    std::cerr << "sintonia campaign: " << e.what() << "\n";
    return 2;
  } catch (const std::runtime_error& e) {  // the journal could not be written
    std::cerr << "sintonia campaign: " << e.what() << "\n";
    code = 1;
  }
  const std::string json = sintonia::json::dump(cp::report_json(*campaign), 2) + "\n";
  const std::string md = cp::report_markdown(*campaign);
  if (!a.report_dir.empty()) {
    try {
      write_file(a.report_dir + "/report.json", json);
      write_file(a.report_dir + "/report.md", md);
    } catch (const std::runtime_error& e) {
      std::cerr << "sintonia campaign: --report " << e.what() << "\n";
      code = code == 0 ? 1 : code;
    }
  }
  std::cout << (a.json ? json : md) << std::flush;
  return code;
}
