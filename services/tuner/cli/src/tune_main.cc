// sintonia-tune, sintonia-watch, sintonia-jobs, sintonia-abort, sintonia-approve, sintonia-reject:
// the job commands over DDS (run through the `sintonia` front end: `sintonia tune ...`). One
// source; SINTONIA_TUNE_CMD names the command each binary is built for.
// Exit codes: 0 done/committed (or the control accepted); 1 rejected, failed, aborted or rolled
// back (the reason on stderr); 2 usage; 3 timeout (no tuner, no reply, or the job not final in time).
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <map>
#include <mutex>
#include <thread>

#include "sintonia/json/json.h"
#include "sintonia/text/text.h"
#include "sintonia/text/wall_clock.h"
#include "sintonia/transport/flags.h"
#include "sintonia/transport/request_reply.h"
#include "sintonia/transport/topics.h"
#include "sintonia/tuner/tune_args.h"

namespace {

namespace st = sintonia::transport;
namespace wire = sintonia::wire;
namespace cli = sintonia::tuner::cli;
namespace json = sintonia::json;
using namespace std::chrono_literals;
using sintonia::text::wall_ns;

constexpr const char* kCmd = SINTONIA_TUNE_CMD;

std::string request_id() {
  static int n = 0;
  return std::string("cli-") + kCmd + "-" + std::to_string(getpid()) + "-" + std::to_string(wall_ns()) + "-" +
         std::to_string(n++);
}

// Latest JobStatus and the JobResult of the jobs seen (both topics keep the last value per job).
class JobWatch {
 public:
  explicit JobWatch(st::Transport& t)
      : status_(t, st::topics::job_status(),
                [this](const wire::JobStatus& s) {
                  std::lock_guard lock(mutex_);
                  status_of_[s.job_id] = s;
                }),
        results_(t, st::topics::job_results(), [this](const wire::JobResult& r) {
          std::lock_guard lock(mutex_);
          result_of_[r.job_id] = r;
        }) {}
  std::optional<wire::JobStatus> status(const std::string& job) {
    std::lock_guard lock(mutex_);
    auto it = status_of_.find(job);
    if (it == status_of_.end()) return std::nullopt;
    return it->second;
  }
  std::optional<wire::JobResult> result(const std::string& job) {
    std::lock_guard lock(mutex_);
    auto it = result_of_.find(job);
    if (it == result_of_.end()) return std::nullopt;
    return it->second;
  }
  std::map<std::string, wire::JobStatus> all() {
    std::lock_guard lock(mutex_);
    return status_of_;
  }
  void forget(const std::string& job) {
    std::lock_guard lock(mutex_);
    status_of_.erase(job);
    result_of_.erase(job);
  }

 private:
  std::mutex mutex_;
  std::map<std::string, wire::JobStatus> status_of_;
  std::map<std::string, wire::JobResult> result_of_;
  st::Subscription<wire::JobStatus> status_;
  st::Subscription<wire::JobResult> results_;
};

// Follows a job to its final result: a progress bar on a TTY, one line per change otherwise.
int follow(JobWatch& watch, const std::string& job, double wait_s, bool json) {
  const bool tty = isatty(STDERR_FILENO) == 1;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(static_cast<long>(wait_s * 1000));
  std::string last;
  while (std::chrono::steady_clock::now() < deadline) {
    if (auto r = watch.result(job)) {
      if (tty && !last.empty()) std::cerr << "\n";
      if (json) std::cout << cli::result_json(*r) << std::endl;
      else std::cout << cli::result_text(*r) << std::flush;
      if (r->final_phase != wire::JobPhase::PHASE_DONE) {
        std::cerr << "sintonia " << kCmd << ": job " << job << " " << cli::phase_text(r->final_phase)
                  << (r->reason.empty() ? "" : ": " + r->reason) << "\n";
      }
      return cli::exit_code_of(r->final_phase) == 0 ? 0 : 1;
    }
    if (auto s = watch.status(job)) {
      const std::string line = cli::status_line(*s);
      if (line != last) {
        if (tty) {
          std::cerr << "\r\033[K" << cli::progress_bar(s->progress_pct, 30) << " " << cli::phase_text(s->phase) << " "
                    << s->message.substr(0, 60) << std::flush;
        } else {
          std::cerr << line << "\n";
        }
        last = line;
      }
    }
    std::this_thread::sleep_for(50ms);
  }
  if (tty && !last.empty()) std::cerr << "\n";
  std::cerr << "sintonia " << kCmd << ": job " << job << " not final after " << wait_s << " s"
            << (last.empty() ? " (no status seen)" : " (last: " + last + ")") << "\n";
  return 3;
}

int tune(st::Transport& t, const cli::TuneArgs& a) {
  JobWatch watch(t);
  st::Requester<wire::TuningRequest, wire::TuningReply> tuning(t, st::topics::kServiceTuning);
  if (!tuning.wait_for_service(std::chrono::milliseconds(static_cast<long>(a.discovery_s * 1000)))) {
    std::cerr << "sintonia tune: no tuner answers on this domain and partition (" << sintonia::text::num(a.discovery_s)
              << " s; --discovery-s waits longer)\n";
    return 3;
  }
  wire::TuningRequest r = a.request;
  r.req.request_id = request_id();
  r.req.sent_ns = wall_ns();
  watch.forget(r.job_id);
  const auto reply = tuning.call(r, 15s);
  if (!reply) {
    std::cerr << "sintonia tune: no TuningReply within 15 s\n";
    return 3;
  }
  if (reply->rep.status != wire::ReplyStatus::STATUS_OK) {
    if (a.json) {
      std::cout << json::dump({{"job_id", r.job_id}, {"rejected", cli::status_text(reply->rep.status)},
                               {"reason", reply->rep.reason}})
                << std::endl;
    }
    std::cerr << "sintonia tune: rejected (" << cli::status_text(reply->rep.status) << "): " << reply->rep.reason << "\n";
    return 1;
  }
  std::cerr << "job " << r.job_id << " accepted\n";
  return follow(watch, r.job_id, a.wait_s, a.json);
}

int jobs(st::Transport& t, const cli::JobArgs& a) {
  JobWatch watch(t);
  std::this_thread::sleep_for(std::chrono::milliseconds(static_cast<long>(std::min(a.wait_s, 2.0) * 1000)));
  const auto all = watch.all();
  if (a.json) {
    json::Json jobs = json::Json::array();
    for (const auto& [id, s] : all) {
      jobs.push_back({{"job_id", id}, {"phase", cli::phase_text(s.phase)}, {"progress_pct", s.progress_pct}});
    }
    std::cout << json::dump(jobs) << std::endl;
  } else {
    if (all.empty()) std::cout << "no jobs\n";
    for (const auto& [id, s] : all) std::cout << cli::status_line(s) << "\n";
  }
  return 0;
}

int control(st::Transport& t, const cli::JobArgs& a, wire::JobAction action) {
  st::Requester<wire::JobControl, wire::JobControlReply> requester(t, st::topics::kServiceJobControl);
  const auto wait = std::chrono::milliseconds(static_cast<long>(a.wait_s * 1000));
  if (!requester.wait_for_service(wait)) {
    std::cerr << "sintonia " << kCmd << ": no tuner answers on this domain and partition\n";
    return 3;
  }
  wire::JobControl c;
  c.req.request_id = request_id();
  c.req.sent_ns = wall_ns();
  c.job_id = a.job_id;
  c.action = action;
  const auto reply = requester.call(c, wait);
  if (!reply) {
    std::cerr << "sintonia " << kCmd << ": no JobControlReply in time\n";
    return 3;
  }
  if (reply->rep.status != wire::ReplyStatus::STATUS_OK) {
    std::cerr << "sintonia " << kCmd << ": " << cli::status_text(reply->rep.status) << ": " << reply->rep.reason << "\n";
    return 1;
  }
  std::cout << "job " << a.job_id << " " << kCmd << ": ok (" << cli::phase_text(reply->phase) << ")\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string> args(argv + 1, argv + argc);
  const std::string cmd = kCmd;
  st::Config tconfig;
  cli::TuneArgs tune_args;
  cli::JobArgs job_args;
  const auto transport_flags = [&tconfig](CLI::App& app) { st::add_transport_flags(app, tconfig); };
  try {
    if (cmd == "tune") {
      const std::string job_id = "job-" + std::to_string(wall_ns() / 1000000) + "-" + std::to_string(getpid());
      tune_args = cli::parse_tune_args(args, job_id, transport_flags);
    } else {
      job_args = cli::parse_job_args(args, cmd != "jobs", cmd, transport_flags);
    }
  } catch (const std::exception& e) {
    std::cerr << "sintonia " << cmd << ": " << e.what() << " (see sintonia " << cmd << " --help)\n";
    return 2;
  }
  if (const auto& help = cmd == "tune" ? tune_args.help : job_args.help) {
    std::cout << *help;
    return 0;
  }
  try {
    tconfig.participant_name = "sintonia-" + cmd;
    auto transport = st::make_transport(tconfig);
    if (cmd == "tune") return tune(*transport, tune_args);
    if (cmd == "jobs") return jobs(*transport, job_args);
    if (cmd == "watch") {
      JobWatch watch(*transport);
      return follow(watch, job_args.job_id, job_args.wait_s, job_args.json);
    }
    if (cmd == "abort") return control(*transport, job_args, wire::JobAction::JOB_ABORT);
    if (cmd == "approve") return control(*transport, job_args, wire::JobAction::JOB_APPROVE);
    return control(*transport, job_args, wire::JobAction::JOB_REJECT);
  } catch (const st::TransportError& e) {
    std::cerr << "sintonia " << cmd << ": " << e.what() << "\n";
    return 1;
  }
}
