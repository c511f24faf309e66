#include "sintonia/recorder/recorder_node.h"

#include <algorithm>
#include <chrono>
#include <future>

#include "sintonia/log/log.h"
#include "sintonia/recorder/dataset_chunks.h"
#include "sintonia/recorder/loop_directory.h"
#include "sintonia/recorder/recording_reader.h"
#include "sintonia/text/text.h"
#include "sintonia/text/wall_clock.h"

namespace sintonia::recorder {
namespace {

using namespace std::chrono_literals;
using text::wall_ns;

wire::DatasetReply refuse(const wire::DatasetRequest& r, wire::ReplyStatus status, std::string reason) {
  wire::DatasetReply reply;
  reply.asset_id = r.asset_id;
  reply.loop_id = r.loop_id;
  reply.experiment_id = r.experiment_id;
  reply.rep.status = status;
  reply.rep.reason = std::move(reason);
  return reply;
}

}  // namespace

RecorderNode::RecorderNode(transport::Transport& transport, NodeConfig config)
    : config_(std::move(config)),
      fs_(config_.sync),
      recorder_(config_.recorder, fs_),
      started_ns_(wall_ns()),
      heartbeat_(transport, transport::topics::heartbeats()),
      chunks_(transport, transport::topics::dataset_chunks()) {
  worker_ = std::thread([this] { run(); });
  samples_ = std::make_unique<transport::Subscription<wire::SampleBatch>>(
      transport, transport::topics::loop_samples(), [this](const wire::SampleBatch& b) { enqueue(b); });
  experiments_ = std::make_unique<transport::Subscription<wire::ExperimentEvent>>(
      transport, transport::topics::experiment_events(),
      [this](const wire::ExperimentEvent& e) { enqueue(e); });
  gains_ = std::make_unique<transport::Subscription<wire::GainState>>(
      transport, transport::topics::gain_state(), [this](const wire::GainState& s) { on_gain_state(s); });
  // A dataset reads the loop's recording: few may wait, so that the last of them is answered
  // within seconds and a burst is answered OVERLOADED at once.
  datasets_ = std::make_unique<transport::Replier<wire::DatasetRequest, wire::DatasetReply>>(
      transport, transport::topics::kServiceDatasets, config_.service_id,
      [this](const wire::DatasetRequest& request) { return answer(request); }, kDatasetsWaiting, kDatasetWorkers);
}

RecorderNode::~RecorderNode() { stop(); }

void RecorderNode::stop() {
  {
    std::lock_guard lock(mutex_);
    closing_ = true;  // a dataset waiting for its last sample answers now
  }
  ingested_.notify_all();
  // Stop the inputs first, so nothing arrives after the files are closed.
  datasets_.reset();
  gains_.reset();
  experiments_.reset();
  samples_.reset();
  {
    std::lock_guard lock(mutex_);
    if (stopping_) return;
    stopping_ = true;
  }
  ready_.notify_all();
  room_.notify_all();
  if (worker_.joinable()) worker_.join();
  recorder_.close();
}

void RecorderNode::enqueue(Work work) {
  {
    std::unique_lock lock(mutex_);
    room_.wait(lock, [&] { return stopping_ || queue_.size() < kQueueCapacity; });
    if (stopping_) return;
    queue_.push_back(std::move(work));
  }
  ready_.notify_one();
}

void RecorderNode::on_gain_state(const wire::GainState& s) {
  const std::string loop = s.asset_id + "/" + s.loop_id;
  {
    std::lock_guard lock(mutex_);
    auto [it, fresh] = last_gain_version_.try_emplace(loop, s.active.version);
    if (!fresh && it->second == s.active.version) return;  // republished state, no new commit
    it->second = s.active.version;
  }
  enqueue(GainCommitEvent{s.asset_id, s.loop_id, s.active.version, text::hex(s.active.hash), s.active.values,
                          s.active_since_step, s.stamp_ns});
}

void RecorderNode::run() {
  std::int64_t next_heartbeat = 0;
  for (;;) {
    std::deque<Work> batch;
    {
      std::unique_lock lock(mutex_);
      ready_.wait_for(lock, 100ms, [&] { return stopping_ || !queue_.empty(); });
      batch.swap(queue_);
      if (stopping_ && batch.empty()) return;
    }
    room_.notify_all();
    const std::int64_t now = wall_ns();
    for (auto& work : batch) {
      handle(work, now);
      note_progress(work);
    }
    ingested_.notify_all();
    recorder_.tick(now);
    for (const auto& line : refusals_.flush(now)) log::error(line);
    for (const auto& w : recorder_.take_warnings()) log::warning("recorder: " + w);
    if (now >= next_heartbeat) {
      publish_heartbeat(now);
      next_heartbeat = now + 1'000'000'000;
    }
  }
}

void RecorderNode::handle(Work& work, std::int64_t now_ns) {
  if (auto* b = std::get_if<wire::SampleBatch>(&work)) {
    const IngestStatus st = recorder_.ingest(*b, now_ns);
    if (st.result == IngestResult::kRejected || st.result == IngestResult::kFailed) {
      for (const auto& line : refusals_.admit("recorder: " + b->asset_id + "/" + b->loop_id + ": " + st.error, now_ns)) {
        log::error(line);
      }
    }
  } else if (auto* e = std::get_if<wire::ExperimentEvent>(&work)) {
    recorder_.ingest(*e, now_ns);
  } else if (auto* g = std::get_if<GainCommitEvent>(&work)) {
    recorder_.ingest(*g, now_ns);
  } else if (auto* f = std::get_if<Flush>(&work)) {
    recorder_.flush(f->asset_id, f->loop_id);  // an unknown loop is reported by the extraction
    std::string open_file;
    for (const auto& l : recorder_.status()) {
      if (l.loop == f->asset_id + "/" + f->loop_id) open_file = l.current_file;
    }
    f->done->set_value(open_file);
  }
}

void RecorderNode::note_progress(const Work& work) {
  std::lock_guard lock(mutex_);
  if (const auto* b = std::get_if<wire::SampleBatch>(&work)) {
    if (b->reference.empty()) return;
    Progress& p = progress_[b->asset_id + "/" + b->loop_id];
    const auto n = static_cast<std::int64_t>(b->reference.size());
    p.last_step = std::max(p.last_step, b->first_step + n - 1);
    p.last_stamp_ns = std::max(p.last_stamp_ns, b->first_stamp_ns + static_cast<std::int64_t>(static_cast<double>(n - 1) * b->ts_s * 1e9));
  } else if (const auto* e = std::get_if<wire::ExperimentEvent>(&work)) {
    if (e->phase == wire::ExperimentPhase::EXPERIMENT_STARTED) return;
    Progress& p = progress_[e->asset_id + "/" + e->loop_id];
    if (p.end_steps.size() >= kEndStepsKept) p.end_steps.erase(p.end_steps.begin());
    p.end_steps[e->experiment_id] = e->step;
  }
}

bool RecorderNode::wait_for_end(const wire::DatasetRequest& r, double wait_s) {
  const std::string loop = r.asset_id + "/" + r.loop_id;
  const auto in = [&] {
    const auto it = progress_.find(loop);
    if (it == progress_.end()) return false;
    const Progress& p = it->second;
    if (r.experiment_id.empty()) return p.last_stamp_ns >= r.to_ns;
    const auto end = p.end_steps.find(r.experiment_id);
    return end != p.end_steps.end() && p.last_step >= end->second;
  };
  std::unique_lock lock(mutex_);
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration<double>(std::clamp(wait_s, 0.0, kMaxWaitS));
  return ingested_.wait_until(lock, deadline, [&] { return closing_ || in(); }) && in();
}

wire::DatasetReply RecorderNode::answer(const wire::DatasetRequest& r) {
  for (auto [field, value] : {std::pair{"asset_id", &r.asset_id}, std::pair{"loop_id", &r.loop_id}}) {
    if (auto err = check_id(field, *value); !err.empty()) return refuse(r, wire::ReplyStatus::STATUS_INVALID, err);
  }
  if (!(r.wait_s >= 0.0)) return refuse(r, wire::ReplyStatus::STATUS_INVALID, "wait_s must be >= 0");
  const bool end_seen = wait_for_end(r, r.wait_s);
  auto flushed = std::make_shared<std::promise<std::string>>();
  auto done = flushed->get_future();
  enqueue(Flush{r.asset_id, r.loop_id, flushed});
  if (done.wait_for(30s) != std::future_status::ready) {
    return refuse(r, wire::ReplyStatus::STATUS_ERROR, "the recorder's writer did not flush " + r.asset_id + "/" + r.loop_id + " within 30 s");
  }
  const LoopFiles lf = read_loop_files(fs_, config_.recorder.output_dir + "/" + r.asset_id + "/" + r.loop_id, done.get());
  for (const auto& q : lf.quarantined) log::warning("recorder: " + q.warning());
  if (!lf.error.empty()) return refuse(r, wire::ReplyStatus::STATUS_ERROR, lf.error);
  if (lf.paths.empty()) {
    return refuse(r, wire::ReplyStatus::STATUS_NOT_FOUND, "no recording of loop " + r.asset_id + "/" + r.loop_id);
  }
  const std::vector<mcap::ByteView> files = lf.views();
  MemorySink sink("dataset " + r.req.request_id, kMaxDatasetBytes);
  const DatasetReply d = answer_dataset_request(
      files, DatasetRequest{r.asset_id, r.loop_id, r.experiment_id, r.from_ns, r.to_ns}, sink);
  if (!d.ok) return refuse(r, wire::ReplyStatus::STATUS_REJECTED, d.error);  // the reason names what exists
  // The chunks go before the reply, on their own reliable stream: the requester holds them when
  // the reply tells it what to expect.
  if (!chunks_.wait_for_readers(1, 5s)) {
    return refuse(r, wire::ReplyStatus::STATUS_ERROR, "nobody reads the dataset chunk stream (" + std::string(transport::topics::dataset_chunks().name) + ")");
  }
  const std::uint32_t count = chunk_count(sink.bytes().size());
  for (std::uint32_t i = 0; i < count; ++i) {
    if (!chunks_.write(chunk_of(sink.bytes(), r.req.request_id, i))) {
      return refuse(r, wire::ReplyStatus::STATUS_ERROR, "cannot send dataset chunk " + std::to_string(i) + " of " + std::to_string(count));
    }
  }
  wire::DatasetReply reply = refuse(r, wire::ReplyStatus::STATUS_OK, "");
  reply.rep.responder = config_.service_id;
  reply.outcome = d.outcome;
  reply.start_ns = d.start_ns;
  reply.end_ns = d.end_ns;
  reply.expected_samples = d.loss.expected;
  reply.received_samples = d.loss.received;
  reply.missing_samples = d.loss.missing;
  reply.duplicate_samples = d.loss.duplicates;
  for (const auto& g : d.loss.gaps) reply.gaps.push_back({g.first_seq, g.count});
  reply.end_seen = end_seen;
  reply.size_bytes = sink.bytes().size();
  reply.chunk_count = count;
  reply.crc32 = mcap::crc32(mcap::ByteView(sink.bytes()));
  return reply;
}

void RecorderNode::publish_heartbeat(std::int64_t now_ns) {
  wire::Heartbeat hb;
  hb.service_id = config_.service_id;
  hb.service_kind = "recorder";
  hb.vendor = config_.vendor;
  hb.seq = ++heartbeat_seq_;
  hb.stamp_ns = now_ns;
  hb.started_ns = started_ns_;
  std::uint64_t recorded = 0, missing = 0, lost_io = 0, failed = 0;
  for (const auto& s : recorder_.status()) {
    recorded += s.samples_recorded;
    missing += s.samples_missing;
    lost_io += s.samples_lost_io;
    if (s.failed) {
      ++failed;
      hb.message += s.loop + ": " + s.error + "; ";
    }
  }
  for (const auto& unseen : recorder_.selected_but_unseen()) hb.message += "no data from selected loop " + unseen + "; ";
  hb.state = failed > 0 ? wire::HealthState::HEALTH_DEGRADED : wire::HealthState::HEALTH_OK;
  hb.counters = {{"samples_recorded", static_cast<double>(recorded)},
                 {"samples_missing", static_cast<double>(missing)},
                 {"samples_lost_io", static_cast<double>(lost_io)},
                 {"loops_failed", static_cast<double>(failed)}};
  heartbeat_.write(hb);
}

}  // namespace sintonia::recorder
