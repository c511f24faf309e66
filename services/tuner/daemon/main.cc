// sintonia-tuner: the tuner daemon (tuning jobs over DDS; see tuner_node.h).
//   sintonia-tuner --config FILE [--state-dir DIR] [--report-dir DIR] [--service-id ID]
//                  [--wait-gains-s S] <transport flags>
// Exit codes (daemon::run): 0 stopped by SIGINT/SIGTERM; 2 bad flags or configuration (one line on
// stderr naming the flag, or the file, line and key); 1 transport or journal failure.
#include <chrono>
#include <iostream>
#include <optional>
#include <thread>

#include "sintonia/daemon/daemon.h"
#include "sintonia/daemon/run.h"
#include "sintonia/daemon/systemd_notify.h"
#include "sintonia/log/log.h"
#include "sintonia/text/text.h"
#include "sintonia/tuner/tuner_node.h"

int main(int argc, char** argv) {
  namespace st = sintonia::transport;
  namespace tu = sintonia::tuner;
  namespace sd = sintonia::daemon;
  namespace ca = sintonia::cli_args;
  tu::TunerNodeConfig config;
  std::string config_path;
  double wait_gains_s = 10.0;
  sd::Service s;
  s.program = "sintonia-tuner";
  s.synopsis = "--config FILE [options] [transport flags]";
  s.description = "The tuner daemon: runs tuning jobs on the loops of a fleet file over DDS.";
  s.flags = [&](CLI::App& app) {
    app.add_option("--config", config_path, "fleet file; its [asset]/[loop] sections are the loops the tuner may tune")
        ->type_name("FILE");
    app.add_option("--state-dir", config.state_dir,
                   "job journal (DIR/journal.bin, fsync per record); interrupted jobs are\n"
                   "recovered at start (rolled back, reported PHASE_FAILED). Without it: no journal")
        ->type_name("DIR");
    app.add_option("--report-dir", config.report_dir, "job reports, DIR/<job_id>/ (default reports)")->type_name("DIR");
    app.add_option("--service-id", config.service_id, "heartbeat, reply and requester identity (default tuner)")
        ->type_name("ID");
    ca::add_number(app, "--wait-gains-s", wait_gains_s, "wait up to S s for every loop's GainState before READY (default 10)")
        ->type_name("S");
  };
  s.configure = [&] {
    if (wait_gains_s < 0) throw std::invalid_argument("--wait-gains-s must be >= 0");
    if (config_path.empty()) throw std::invalid_argument("--config FILE is required");
    if (config.report_dir.empty()) throw std::invalid_argument("--report-dir must not be empty");
    if (config.service_id.empty()) throw std::invalid_argument("--service-id must not be empty");
    config.loops = tu::loops_from_fleet_file(config_path);
    if (config.loops.empty()) throw std::invalid_argument(config_path + ": no [loop] sections: nothing to tune");
  };
  s.serve = [&](st::Config& tconfig) {
    tconfig.participant_name = config.service_id;
    config.vendor = std::string(st::to_string(tconfig.backend));
    auto transport = st::make_transport(tconfig);
    const std::size_t loops = config.loops.size();
    std::optional<tu::TunerNode> node;
    node.emplace(*transport, std::move(config));
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::milliseconds(static_cast<long>(wait_gains_s * 1000));
    while (!sd::stop_requested() && node->counters().gain_states_seen < loops &&
           std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    const tu::TunerCounters c0 = node->counters();
    // A configuration that reaches nobody says so (deploy/README.md: which hosts must reach which).
    for (const std::string& loop : node->loops_without_gain_state()) {
      sintonia::log::warning("tuner: loop " + loop + ": no GainState within " + sintonia::text::num(wait_gains_s) +
                             " s: is its controller running, and does this host's DDS configuration reach it?");
    }
    if (c0.recorders == 0) sintonia::log::warning("tuner: no recorder discovered: jobs will fail at their dataset");
    sd::ready("READY tuner loops=" + std::to_string(loops) + " gain_states=" + std::to_string(c0.gain_states_seen) +
              " controllers=" + std::to_string(c0.controllers) + " recorders=" + std::to_string(c0.recorders) +
              " recovered=" + std::to_string(c0.jobs_recovered));
    sd::Watchdog watchdog;
    while (!sd::stop_requested()) {
      watchdog.tick();
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    sd::notify("STOPPING=1");
    node->stop();
    const tu::TunerCounters c = node->counters();
    std::cout << "STOPPED tuner requests=" << c.requests << " accepted=" << c.accepted << " controls=" << c.controls
              << " calls_failed=" << c.calls_failed << std::endl;
    return 0;
  };
  return sd::run(s, argc, argv);
}
