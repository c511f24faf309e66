#include "sintonia/tuner/tuner_node.h"

#include <chrono>
#include <cinttypes>
#include <cstdio>
#include <filesystem>
#include <future>
#include <stdexcept>

#include "sintonia/recorder/recording_reader.h"
#include "sintonia/controller/controller_config.h"
#include "sintonia/controller/gain_book.h"
#include "sintonia/log/log.h"
#include "sintonia/text/text.h"
#include "sintonia/text/wall_clock.h"
#include "sintonia/tuner/journal_replay.h"
#include "sintonia/tuner/report_writer.h"

namespace sintonia::tuner {
namespace {

using namespace std::chrono_literals;
using text::wall_ns;

std::chrono::milliseconds ms(double s) { return std::chrono::milliseconds(static_cast<std::int64_t>(s * 1000.0)); }

std::string key(const std::string& asset, const std::string& loop) { return asset + "/" + loop; }

}  // namespace

// A few threads carrying out blocking calls: those posted with the same key in order, on one
// thread; the others in parallel.
class TunerNode::Outbox {
 public:
  explicit Outbox(std::size_t threads) {
    for (std::size_t i = 0; i < threads; ++i) lanes_.push_back(std::make_unique<Lane>());
  }
  void post(const std::string& key, std::function<void()> call) {
    lanes_[std::hash<std::string>{}(key) % lanes_.size()]->post(std::move(call));
  }
  void stop() {
    for (auto& lane : lanes_) lane->stop();
  }

 private:
  class Lane {
   public:
    Lane() : thread_([this] { run(); }) {}
    ~Lane() { stop(); }
    void post(std::function<void()> call) {
      {
        std::lock_guard lock(mutex_);
        if (stopping_) return;
        calls_.push_back(std::move(call));
      }
      ready_.notify_one();
    }
    void stop() {
      {
        std::lock_guard lock(mutex_);
        stopping_ = true;
      }
      ready_.notify_all();
      if (thread_.joinable()) thread_.join();
    }

   private:
    void run() {
      for (;;) {
        std::function<void()> call;
        {
          std::unique_lock lock(mutex_);
          ready_.wait(lock, [&] { return stopping_ || !calls_.empty(); });
          if (stopping_) return;  // calls not yet made are dropped: the journal covers a restart
          call = std::move(calls_.front());
          calls_.pop_front();
        }
        call();
      }
    }
    std::mutex mutex_;
    std::condition_variable ready_;
    std::deque<std::function<void()>> calls_;
    bool stopping_ = false;
    std::thread thread_;
  };
  std::vector<std::unique_ptr<Lane>> lanes_;
};

std::vector<LoopConfig> loops_from_fleet_file(const std::string& path) {
  std::vector<LoopConfig> out;
  for (const controller::AssetConfig& a : controller::controller_assets_from(fleet::read_fleet_file(path))) {
    for (std::size_t i = 0; i < a.levels.size(); ++i) {
      const controller::LevelConfig& l = a.levels[i];
      const controller::LoopSpec& spec = l.hosted.spec;
      LoopConfig c;
      c.descriptor.asset_id = a.asset_id;
      c.descriptor.loop_id = l.loop_id;
      c.descriptor.controller_class = spec.controller_class;
      c.descriptor.ts_s = spec.ts_s;
      c.descriptor.outer_loop_id = i > 0 ? a.levels[i - 1].loop_id : "";
      c.descriptor.measured_signal = "y[" + std::to_string(l.measure_index) + "]";
      c.descriptor.schedule_signal = l.schedule_index >= 0 ? "y[" + std::to_string(l.schedule_index) + "]" : "";
      for (std::size_t g = 0; g < spec.gain_names.size(); ++g) {
        c.descriptor.bounds.push_back({spec.gain_names[g], spec.bounds[g].min, spec.bounds[g].max});
      }
      c.descriptor.allowed_requesters = l.hosted.allowed_requesters;
      c.spec = spec;
      const controller::GainBook book(spec, l.hosted.initial_values);
      const controller::GainVersion& s = *book.active();
      c.active.asset_id = a.asset_id;
      c.active.loop_id = l.loop_id;
      c.active.controller_class = c.descriptor.controller_class;
      c.active.version = s.version;
      c.active.hash = s.hash;
      c.active.names = s.names;
      c.active.values = s.values;
      out.push_back(std::move(c));
    }
  }
  return out;
}

TunerNode::TunerNode(transport::Transport& transport, TunerNodeConfig config)
    : config_(std::move(config)),
      started_(std::chrono::steady_clock::now()),
      started_ns_(wall_ns()),
      engine_(config_.loops, EngineOptions{config_.service_id, config_.report_dir, {}}),
      status_(transport, transport::topics::job_status()),
      results_(transport, transport::topics::job_results()),
      heartbeat_(transport, transport::topics::heartbeats()),
      experiments_(transport, transport::topics::kServiceExperiments),
      gains_(transport, transport::topics::kServiceGains),
      datasets_(transport) {
  if (config_.report_dir.empty()) throw std::invalid_argument("report_dir must not be empty");
  if (!config_.state_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(config_.state_dir, ec);
    if (ec) throw std::invalid_argument("state_dir: cannot create " + config_.state_dir + ": " + ec.message());
    journal_ = std::make_unique<JournalWriter>(config_.state_dir + "/journal.bin");
    std::vector<JournalRecord> ended = journal_->existing().records;
    std::uint64_t next_seq = 1;
    for (const auto& r : ended) next_seq = std::max(next_seq, r.seq + 1);
    for (auto& rec : replay_journal(journal_->existing().records, next_seq)) {
      log::warning("tuner: job " + rec.job_id + " interrupted in " + phase_name(rec.interrupted_phase) + ": " +
                   rec.reason);
      ++counters_.jobs_recovered;
      for (auto& a : rec.actions) {
        if (const auto* w = std::get_if<WriteJournal>(&a)) ended.push_back(w->record);
        recovery_.push_back(std::move(a));
      }
    }
    engine_.restore(ended);
  }
  experiment_box_ = std::make_unique<Outbox>(kCallThreads);
  gain_box_ = std::make_unique<Outbox>(kCallThreads);
  dataset_box_ = std::make_unique<Outbox>(kDatasetThreads);
  worker_ = std::thread([this] { run(); });
  if (!recovery_.empty()) {
    enqueue([this] { carry_out(std::move(recovery_)); });
  }
  events_ = std::make_unique<transport::Subscription<wire::ExperimentEvent>>(
      transport, transport::topics::experiment_events(), [this](const wire::ExperimentEvent& e) {
        {
          std::lock_guard lock(mutex_);
          ExperimentSpan& span = experiments_seen_[e.experiment_id];
          span.loop_id = e.loop_id;
          if (e.phase == wire::ExperimentPhase::EXPERIMENT_STARTED) span.start_ns = e.stamp_ns;
          else span.end_ns = e.stamp_ns;
        }
        if (e.phase == wire::ExperimentPhase::EXPERIMENT_STARTED) return;
        enqueue([this, e] { carry_out(engine_.on_experiment_event(e.experiment_id, e.phase, e.reason, now_s())); });
      });
  gain_state_ = std::make_unique<transport::Subscription<wire::GainState>>(
      transport, transport::topics::gain_state(), [this](const wire::GainState& s) {
        {
          std::lock_guard lock(mutex_);
          active_version_[key(s.asset_id, s.loop_id)] = s.active.version;
        }
        enqueue([this, s] { carry_out(engine_.on_gain_state(s, now_s())); });
      });
  samples_ = std::make_unique<transport::Subscription<wire::SampleBatch>>(
      transport, transport::topics::loop_samples(), [this](const wire::SampleBatch& b) {
        if (b.experiment_id.empty()) return;  // only experiments' samples: guarded trials watch them
        enqueue([this, b] {
          carry_out(engine_.on_trial_samples(b.experiment_id, b.first_step, b.reference, b.measurement, b.control,
                                             now_s()));
        });
      });
  tuning_ = std::make_unique<transport::Replier<wire::TuningRequest, wire::TuningReply>>(
      transport, transport::topics::kServiceTuning, config_.service_id,
      [this](const wire::TuningRequest& r) { return on_request(r); });
  control_ = std::make_unique<transport::Replier<wire::JobControl, wire::JobControlReply>>(
      transport, transport::topics::kServiceJobControl, config_.service_id,
      [this](const wire::JobControl& c) { return on_control(c); });
}

TunerNode::~TunerNode() { stop(); }

void TunerNode::stop() {
  control_.reset();
  tuning_.reset();
  samples_.reset();
  gain_state_.reset();
  events_.reset();
  {
    std::lock_guard lock(mutex_);
    if (stopping_) return;
    stopping_ = true;
  }
  ready_.notify_all();
  if (worker_.joinable()) worker_.join();
  if (experiment_box_) experiment_box_->stop();
  if (gain_box_) gain_box_->stop();
  if (dataset_box_) dataset_box_->stop();
}

TunerCounters TunerNode::counters() const {
  std::lock_guard lock(mutex_);
  TunerCounters c = counters_;
  c.gain_states_seen = 0;
  for (const auto& l : config_.loops) c.gain_states_seen += active_version_.count(key(l.descriptor.asset_id, l.descriptor.loop_id));
  c.controllers = experiments_.responders();
  c.recorders = datasets_.recorders();
  return c;
}

std::vector<std::string> TunerNode::loops_without_gain_state() const {
  std::lock_guard lock(mutex_);
  std::vector<std::string> out;
  for (const auto& l : config_.loops) {
    const std::string k = key(l.descriptor.asset_id, l.descriptor.loop_id);
    if (!active_version_.count(k)) out.push_back(k);
  }
  return out;
}

double TunerNode::now_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
}

std::string TunerNode::next_request_id() {
  char text[64];
  std::snprintf(text, sizeof text, "%s-%" PRIx64 "-%" PRIu64, config_.service_id.c_str(),
                static_cast<std::uint64_t>(started_ns_), ++request_seq_);
  return text;
}

void TunerNode::enqueue(Work work) {
  {
    std::lock_guard lock(mutex_);
    if (stopping_) return;
    queue_.push_back(std::move(work));
  }
  ready_.notify_one();
}

void TunerNode::run() {
  auto next_tick = std::chrono::steady_clock::now();
  auto next_beat = next_tick;
  for (;;) {
    std::deque<Work> batch;
    {
      std::unique_lock lock(mutex_);
      ready_.wait_until(lock, next_tick, [&] { return stopping_ || !queue_.empty(); });
      if (stopping_) return;
      batch.swap(queue_);
    }
    for (auto& w : batch) {
      try {
        w();
      } catch (const std::exception& e) {
        log::error(std::string("tuner: ") + e.what());
      }
    }
    const auto now = std::chrono::steady_clock::now();
    if (now >= next_tick) {
      try {
        carry_out(engine_.on_time(now_s()));
      } catch (const std::exception& e) {
        log::error(std::string("tuner: on_time: ") + e.what());
      }
      next_tick = now + 100ms;
    }
    if (now >= next_beat) {
      publish_heartbeat();
      next_beat = now + 1s;
    }
  }
}

template <class Reply, class Decide>
Reply TunerNode::ask_worker(const std::string& job_id, Decide decide) {
  auto verdict = std::make_shared<std::promise<Reply>>();
  auto answered = verdict->get_future();
  enqueue([this, job_id, verdict, decide = std::move(decide)] {
    std::vector<Action> actions;
    try {
      auto decided = decide();
      actions = std::move(decided.second);
      verdict->set_value(decided.first);  // answer first: the actions may take a while
    } catch (const std::exception& e) {
      Reply reply;
      reply.job_id = job_id;
      reply.rep.status = wire::ReplyStatus::STATUS_ERROR;
      reply.rep.reason = e.what();
      verdict->set_value(reply);
      return;
    }
    carry_out(std::move(actions));  // its failures are the job's (carry_out), not the reply's
  });
  // Requests are bounded (limits.h), so the worker answers in milliseconds; a stop never waits
  // long on this.
  if (answered.wait_for(3s) != std::future_status::ready) {
    Reply busy;
    busy.job_id = job_id;
    busy.rep.responder = config_.service_id;
    busy.rep.status = wire::ReplyStatus::STATUS_ERROR;
    busy.rep.reason = "tuner worker did not answer within 3 s (stopping?)";
    return busy;
  }
  return answered.get();
}

wire::TuningReply TunerNode::on_request(const wire::TuningRequest& r) {
  return ask_worker<wire::TuningReply>(r.job_id, [this, r] {
    RequestOutcome o = engine_.on_request(r, now_s());
    {
      std::lock_guard lock(mutex_);
      ++counters_.requests;
      if (o.reply.rep.status == wire::ReplyStatus::STATUS_OK) ++counters_.accepted;
    }
    return std::pair{o.reply, std::move(o.actions)};
  });
}

wire::JobControlReply TunerNode::on_control(const wire::JobControl& c) {
  return ask_worker<wire::JobControlReply>(c.job_id, [this, c] {
    ControlOutcome o = engine_.on_control(c, now_s());
    {
      std::lock_guard lock(mutex_);
      ++counters_.controls;
    }
    return std::pair{o.reply, std::move(o.actions)};
  });
}

void TunerNode::carry_out(std::vector<Action> actions) {
  {
    std::lock_guard lock(mutex_);
    counters_.actions += actions.size();
  }
  std::vector<Action> failed_journal;  // what the engine does about a journal it cannot write
  for (auto& a : actions) {
    if (auto* s = std::get_if<StartExperiment>(&a)) {
      start_experiment(*s);
    } else if (auto* st = std::get_if<StopExperiment>(&a)) {
      stop_experiment(*st);
    } else if (auto* d = std::get_if<RequestDataset>(&a)) {
      request_dataset(*d);
    } else if (auto* g = std::get_if<wire::GainRequest>(&a)) {
      gain_command(*g);
    } else if (auto* ps = std::get_if<PublishStatus>(&a)) {
      wire::JobStatus status = ps->status;
      if (status.stamp_ns == 0) status.stamp_ns = wall_ns();
      status_.write(status);
    } else if (auto* pr = std::get_if<PublishResult>(&a)) {
      results_.write(pr->result);
      log::write(pr->result.final_phase == wire::JobPhase::PHASE_DONE ? log::Level::kInfo : log::Level::kWarning,
                 "tuner: job " + pr->result.job_id + " " + phase_name(pr->result.final_phase) +
                     (pr->result.reason.empty() ? "" : ": " + pr->result.reason));
    } else if (auto* j = std::get_if<WriteJournal>(&a)) {
      if (!journal_) continue;
      try {
        journal_->append(j->record);
      } catch (const std::exception& e) {
        log::error("tuner: journal of job " + j->record.job_id + ": " + e.what());
        for (auto& f : engine_.on_journal_failure(j->record.job_id, e.what(), now_s())) failed_journal.push_back(std::move(f));
      }
    } else if (auto* w = std::get_if<WriteReport>(&a)) {
      try {
        write_report(w->report, config_.report_dir);
      } catch (const std::exception& e) {  // the job's outcome stands; the operator sees why its report is short
        log::error("tuner: report of job " + w->report.job_id + ": " + e.what());
      }
    }
  }
  // The journal records of an ending job fail again; the engine ends a job once, so this stops.
  if (!failed_journal.empty()) carry_out(std::move(failed_journal));
}

void TunerNode::start_experiment(const StartExperiment& s) {
  wire::ExperimentCommand cmd;
  cmd.req.request_id = next_request_id();
  cmd.req.requester = config_.service_id;
  cmd.req.sent_ns = wall_ns();
  cmd.asset_id = s.asset_id;
  cmd.loop_id = s.loop_id;
  cmd.experiment_id = s.experiment_id;
  cmd.action = wire::ExperimentAction::EXPERIMENT_START;
  cmd.design = s.design;
  cmd.job_id = s.job_id;
  cmd.lease_s = s.lease_s;
  experiment_box_->post(s.asset_id, [this, cmd, id = s.experiment_id] {
    // A fresh participant (a restart's recovery) may not have matched the service yet: a request
    // written before the match is lost (command topics are volatile).
    experiments_.wait_for_service(ms(config_.call_timeout_s));
    const auto ack = experiments_.call(cmd, ms(config_.call_timeout_s));
    const bool ok = ack && ack->rep.status == wire::ReplyStatus::STATUS_OK;
    const std::string reason = !ack ? "no ExperimentAck from the controller within " +
                                          std::to_string(static_cast<int>(config_.call_timeout_s)) + " s"
                                    : ack->rep.reason;
    if (!ok) {
      std::lock_guard lock(mutex_);
      ++counters_.calls_failed;
    }
    const std::int64_t start_step = ack ? ack->start_step : -1;
    const std::uint64_t incarnation = ack ? ack->incarnation : 0;
    enqueue([this, id, ok, reason, start_step, incarnation] {
      carry_out(engine_.on_experiment_ack(id, ok, reason, start_step, incarnation, now_s()));
    });
  });
}

void TunerNode::stop_experiment(const StopExperiment& s) {
  wire::ExperimentCommand cmd;
  cmd.req.request_id = next_request_id();
  cmd.req.requester = config_.service_id;
  cmd.req.sent_ns = wall_ns();
  cmd.asset_id = s.asset_id;
  cmd.loop_id = s.loop_id;
  cmd.experiment_id = s.experiment_id;
  cmd.action = wire::ExperimentAction::EXPERIMENT_STOP;
  cmd.job_id = s.job_id;
  cmd.lease_s = kRecoveryLeaseS;
  experiment_box_->post(s.asset_id, [this, cmd] {
    experiments_.wait_for_service(ms(config_.call_timeout_s));
    const auto ack = experiments_.call(cmd, ms(config_.call_timeout_s));
    if (!ack || ack->rep.status != wire::ReplyStatus::STATUS_OK) {
      // The engine does not wait for the stop: the controller ends the experiment by itself, or
      // it was over already.
      log::warning("tuner: stop of experiment " + cmd.experiment_id + ": " + (ack ? ack->rep.reason : "no reply"));
    }
  });
}

void TunerNode::request_dataset(const RequestDataset& d) {
  dataset_box_->post(d.asset_id, [this, d] {
    Dataset ds;
    ds.experiment_id = d.experiment_id;
    ds.loop_id = d.loop_id;
    std::string problem;
    for (int attempt = 0; attempt < config_.dataset_attempts; ++attempt) {
      if (attempt > 0) std::this_thread::sleep_for(500ms);
      wire::DatasetRequest req;
      req.req.request_id = next_request_id();
      req.req.requester = config_.service_id;
      req.req.sent_ns = wall_ns();
      req.asset_id = d.asset_id;
      req.loop_id = d.loop_id;
      req.experiment_id = d.experiment_id;
      req.wait_s = config_.dataset_wait_s;
      {
        // The experiment excited another level: its markers are on that level; this level's
        // samples over the same span are asked for by time.
        std::lock_guard lock(mutex_);
        const auto it = experiments_seen_.find(d.experiment_id);
        if (it != experiments_seen_.end() && it->second.loop_id != d.loop_id && it->second.end_ns > 0) {
          req.experiment_id.clear();
          req.from_ns = it->second.start_ns;
          req.to_ns = it->second.end_ns;
        }
      }
      const std::string attempt_note = " (attempt " + std::to_string(attempt + 1) + ")";
      datasets_.wait_for_service(ms(config_.call_timeout_s));
      const auto got = datasets_.fetch(req, ms(config_.dataset_wait_s + config_.call_timeout_s), problem);
      if (!got) {
        log::warning("tuner: dataset " + d.experiment_id + ": " + problem + attempt_note);
        continue;
      }
      const wire::DatasetReply& rep = got->reply;
      if (rep.rep.status != wire::ReplyStatus::STATUS_OK) {
        problem = "recorder: " + rep.rep.reason;
        log::warning("tuner: dataset " + d.experiment_id + ": " + problem + attempt_note);
        continue;
      }
      try {
        const auto loops = recorder::load_loops({recorder::mcap::ByteView(got->file)});
        const auto it = loops.find(key(d.asset_id, d.loop_id));
        if (it == loops.end()) {
          problem = "the recorder's dataset holds no samples of " + key(d.asset_id, d.loop_id);
          break;
        }
        ds.reference.clear();
        ds.measurement.clear();
        ds.control.clear();
        ds.schedule.clear();
        for (const auto& row : it->second.samples) {
          ds.reference.push_back(row.reference);
          ds.measurement.push_back(row.measurement);
          ds.control.push_back(row.control);
          ds.schedule.push_back(row.schedule);
        }
        ds.expected_samples = rep.expected_samples;
        ds.received_samples = rep.received_samples;
        ds.gap_count = rep.gaps.size();
        problem.clear();
      } catch (const std::exception& e) {
        problem = "the recorder's dataset: " + std::string(e.what());
        break;
      }
      if (!rep.end_seen) {  // the recorder waited for the rest in vain: what is missing is lost
        problem = "the recorder did not receive the experiment's last sample within " +
                  text::num(config_.dataset_wait_s) + " s (it holds " + std::to_string(ds.received_samples) +
                  " of its samples)";
      }
      break;
    }
    if (!problem.empty()) {
      log::error("tuner: dataset of " + key(d.asset_id, d.loop_id) + " (" + d.experiment_id + "): " + problem);
      {
        std::lock_guard lock(mutex_);
        ++counters_.calls_failed;
      }
      enqueue([this, d, problem] {
        carry_out(engine_.on_dataset_error(d.experiment_id, d.loop_id, problem, now_s()));
      });
      return;
    }
    enqueue([this, ds] { carry_out(engine_.on_dataset(ds, now_s())); });
  });
}

void TunerNode::gain_command(wire::GainRequest req) {
  if (req.req.request_id.empty()) req.req.request_id = next_request_id();
  req.req.requester = config_.service_id;
  req.req.sent_ns = wall_ns();
  gain_box_->post(req.asset_id, [this, req] {
    gains_.wait_for_service(ms(config_.call_timeout_s));
    const auto rep = gains_.call(req, ms(config_.call_timeout_s));
    GainReplyEvent e;
    e.asset_id = req.asset_id;
    e.loop_id = req.loop_id;
    e.request_id = req.req.request_id;
    e.action = req.action;
    e.answered = rep.has_value();
    if (rep) {
      e.status = rep->rep.status;
      e.reason = rep->rep.reason;
      e.active_version = rep->active_version;
      e.active_hash = rep->active_hash;
      e.staged_version = rep->staged_version;
      e.staged_hash = rep->staged_hash;
    } else {
      e.reason = "no GainReply from the controller within " + std::to_string(static_cast<int>(config_.call_timeout_s)) + " s";
    }
    if (!e.ok()) {
      std::lock_guard lock(mutex_);
      ++counters_.calls_failed;
    }
    enqueue([this, e] { carry_out(engine_.on_gain_reply(e, now_s())); });
  });
}

void TunerNode::publish_heartbeat() {
  wire::Heartbeat hb;
  hb.service_id = config_.service_id;
  hb.service_kind = "tuner";
  hb.vendor = config_.vendor;
  hb.seq = ++heartbeat_seq_;
  hb.stamp_ns = wall_ns();
  hb.started_ns = started_ns_;
  const TunerCounters c = counters();
  hb.state = wire::HealthState::HEALTH_OK;
  hb.counters = {{"requests", static_cast<double>(c.requests)},
                 {"accepted", static_cast<double>(c.accepted)},
                 {"controls", static_cast<double>(c.controls)},
                 {"active_jobs", static_cast<double>(engine_.active_jobs())},
                 {"calls_failed", static_cast<double>(c.calls_failed)},
                 {"jobs_recovered", static_cast<double>(c.jobs_recovered)}};
  heartbeat_.write(hb);
}

}  // namespace sintonia::tuner
