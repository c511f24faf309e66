// sintonia-record: user commands over recordings (`sintonia record ...` execs this).
// Exit codes: 0 ok; 1 a file problem (unreadable, not MCAP, not closed or corrupt, unknown loop or
// experiment, or gaps present with --fail-on-gaps); 2 usage error.
#include <dirent.h>
#include <sys/stat.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "sintonia/cli_args/cli_args.h"
#include "sintonia/json/json.h"
#include "sintonia/recorder/loop_directory.h"
#include "sintonia/recorder/posix_file.h"
#include "sintonia/recorder/recorder.h"
#include "sintonia/recorder/recording_reader.h"
#include "sintonia/recorder/recover.h"
#include "sintonia/recorder/render.h"

namespace {

using namespace sintonia::recorder;
namespace cli_args = sintonia::cli_args;

constexpr int kOk = 0;
constexpr int kFileProblem = 1;
constexpr int kUsage = 2;

constexpr const char* kSynopsis = "info|export|dataset|recover [options] PATH... (see COMMAND --help)";
constexpr const char* kDescription = "Inspect, export and repair Sintonia recordings (MCAP).";
constexpr const char* kFooter = R"(PATH is an .mcap file or a directory (searched recursively for *.mcap, in name order).
A loop's files are <dir>/<asset>/<loop>/<start_ns>_<index>.mcap. Files the recorder moved aside
because they do not parse (<name>.mcap.quarantined) are listed by info, with the reason.

Exit codes: 0 ok; 1 file problem (unreadable, not MCAP, not closed/corrupt, unknown loop or
experiment, gaps present with --fail-on-gaps); 2 usage error.

Examples:
  sintonia-record info /var/lib/sintonia/rec/quad/roll
  sintonia-record info --json --fail-on-gaps rec/quad/roll/1765580000000000000_0000.mcap
  sintonia-record export --loop quad/roll --experiment exp-42 --out exp42.csv rec/
  sintonia-record export --from 1765580000000000000 --to 1765580060000000000 rec/quad/roll > a.csv
  sintonia-record dataset --loop quad/roll --experiment exp-42 --out /shared/datasets/exp42.mcap rec/
  sintonia-record recover crashed.mcap repaired.mcap
)";

struct UsageError {
  std::string message;
};

// Recordings under `path` into `out`; files the recorder quarantined (<name>.mcap.quarantined,
// loop_directory.h) into `quarantined`.
void collect(const std::string& path, std::vector<std::string>& out, std::vector<std::string>& quarantined) {
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode)) {
    std::vector<std::string> names;
    if (DIR* d = ::opendir(path.c_str())) {
      while (dirent* e = ::readdir(d)) {
        const std::string n = e->d_name;
        if (n != "." && n != "..") names.push_back(n);
      }
      ::closedir(d);
    }
    std::sort(names.begin(), names.end());
    const std::string suffix = kQuarantineSuffix;
    for (const auto& n : names) {
      const std::string p = path + "/" + n;
      struct stat s2 {};
      if (::stat(p.c_str(), &s2) == 0 && S_ISDIR(s2.st_mode)) {
        collect(p, out, quarantined);
      } else if (n.size() > 5 && n.substr(n.size() - 5) == ".mcap") {
        out.push_back(p);
      } else if (n.size() > 5 + suffix.size() && n.substr(n.size() - 5 - suffix.size()) == ".mcap" + suffix) {
        quarantined.push_back(p);
      }
    }
    return;
  }
  out.push_back(path);  // a missing file is reported when read
}

// The flags of every command (each declares its own, setup() below).
struct Args {
  std::vector<std::string> paths;
  bool json = false, fail_on_gaps = false;
  std::optional<std::string> loop, experiment, from, to, out, compression;
};

std::int64_t parse_ns(const std::string& opt, const std::string& v) {
  try {
    std::size_t used = 0;
    const long long x = std::stoll(v, &used);
    if (used != v.size()) throw std::invalid_argument("trailing");
    return x;
  } catch (const std::exception&) {
    throw UsageError{opt + " must be an integer number of ns since the epoch (got \"" + v + "\")"};
  }
}

std::vector<std::string> files_of(const std::vector<std::string>& paths,
                                  std::vector<std::string>* quarantined = nullptr) {
  if (paths.empty()) throw UsageError{"no PATH given"};
  std::vector<std::string> files, moved_aside;
  for (const auto& p : paths) collect(p, files, moved_aside);
  if (files.empty() && (quarantined == nullptr || moved_aside.empty())) {
    throw UsageError{"no .mcap files under the given paths"};
  }
  if (quarantined != nullptr) *quarantined = std::move(moved_aside);
  return files;
}

// A quarantined file is a file problem: it is listed with the reason it does not parse.
int info_quarantined(const Args& a, const std::string& f) {
  sintonia::recorder::mcap::Bytes bytes;
  std::string reason;
  if (read_file(f, bytes, reason)) {
    std::map<std::string, LoopRecording> loops;
    reason = read_recording(bytes, loops);
  }
  if (a.json) {
    std::cout << sintonia::json::dump({{"file", f}, {"quarantined", true}, {"problem", reason}}) << "\n";
  } else {
    std::cout << f << ": quarantined by the recorder (" << (reason.empty() ? "it parses now" : reason) << ")\n";
  }
  return kFileProblem;
}

int cmd_info(const Args& a) {
  int rc = kOk;
  std::vector<std::string> quarantined;
  const auto files = files_of(a.paths, &quarantined);
  for (const auto& f : quarantined) rc = info_quarantined(a, f);
  for (const auto& f : files) {
    sintonia::recorder::mcap::Bytes bytes;
    std::string err;
    if (!read_file(f, bytes, err)) {
      std::cerr << "sintonia-record: " << err << "\n";
      rc = kFileProblem;
      continue;
    }
    try {
      const FileInfo info = inspect_file(bytes);
      std::cout << (a.json ? info_json(f, info) + "\n" : info_text(f, info) + "\n");
      if (!info.scan.complete || !info.index_problem.empty()) rc = kFileProblem;
      if (a.fail_on_gaps && info.has_gaps()) rc = kFileProblem;
    } catch (const std::exception& e) {
      std::cerr << "sintonia-record: " << f << ": " << e.what() << "\n";
      rc = kFileProblem;
    }
  }
  return rc;
}

struct Selection {
  DatasetRequest req;
  bool whole = false;
};

Selection selection_of(const Args& a, const std::map<std::string, LoopRecording>& loops, bool need_range) {
  Selection s;
  std::string loop;
  if (a.loop) {
    loop = *a.loop;
  } else if (loops.size() == 1) {
    loop = loops.begin()->first;
  } else {
    std::string known;
    for (const auto& [k, l] : loops) known += " " + k;
    throw UsageError{"--loop ASSET/LOOP is needed: the files hold loops" + (known.empty() ? std::string(" (none)") : known)};
  }
  const auto slash = loop.find('/');
  if (slash == std::string::npos) throw UsageError{"--loop must be ASSET/LOOP (got \"" + loop + "\")"};
  s.req.asset_id = loop.substr(0, slash);
  s.req.loop_id = loop.substr(slash + 1);
  const bool exp = a.experiment.has_value();
  const bool from = a.from.has_value();
  const bool to = a.to.has_value();
  if (exp && (from || to)) throw UsageError{"give --experiment or --from/--to, not both"};
  if (from != to) throw UsageError{"--from and --to go together"};
  if (exp) {
    s.req.experiment_id = *a.experiment;
  } else if (from) {
    s.req.from_ns = parse_ns("--from", *a.from);
    s.req.to_ns = parse_ns("--to", *a.to);
  } else if (need_range) {
    throw UsageError{"give --experiment ID or --from NS --to NS"};
  } else {
    s.whole = true;
    s.req.from_ns = std::numeric_limits<std::int64_t>::min();
    s.req.to_ns = std::numeric_limits<std::int64_t>::max();
  }
  return s;
}

std::string loss_json(const Dataset& d) {
  sintonia::json::Json gaps = sintonia::json::Json::array();
  for (const auto& g : d.loss.gaps) gaps.push_back({{"first_seq", g.first_seq}, {"count", g.count}});
  return sintonia::json::dump({{"loop", d.request.asset_id + "/" + d.request.loop_id},
                               {"experiment_id", d.request.experiment_id}, {"outcome", d.outcome},
                               {"start_ns", d.start_ns}, {"end_ns", d.end_ns}, {"expected", d.loss.expected},
                               {"received", d.loss.received}, {"missing", d.loss.missing},
                               {"duplicates", d.loss.duplicates}, {"complete", d.loss.complete()},
                               {"gaps", std::move(gaps)}});
}

// Shared by export and dataset: loads the files, returns nullopt-like rc on failure.
int load(const std::vector<std::string>& files, std::vector<sintonia::recorder::mcap::Bytes>& store,
         std::map<std::string, LoopRecording>& loops) {
  std::vector<sintonia::recorder::mcap::ByteView> views;
  for (const auto& f : files) {
    store.emplace_back();
    std::string err;
    if (!read_file(f, store.back(), err)) {
      std::cerr << "sintonia-record: " << err << "\n";
      return kFileProblem;
    }
  }
  for (const auto& b : store) views.emplace_back(b);
  try {
    loops = load_loops(views);
  } catch (const std::exception& e) {
    std::cerr << "sintonia-record: " << e.what() << "\n";
    return kFileProblem;
  }
  return kOk;
}

int cmd_export(const Args& a) {
  const auto files = files_of(a.paths);
  std::vector<sintonia::recorder::mcap::Bytes> store;
  std::map<std::string, LoopRecording> loops;
  if (int rc = load(files, store, loops); rc != kOk) return rc;
  const Selection s = selection_of(a, loops, false);
  Dataset d;
  try {
    d = extract_dataset(loops, s.req);
  } catch (const DatasetError& e) {
    std::cerr << "sintonia-record: " << e.what() << "\n";
    return kFileProblem;
  }
  if (a.out) {
    std::ofstream out(*a.out);
    if (!out) {
      std::cerr << "sintonia-record: cannot write " << *a.out << "\n";
      return kFileProblem;
    }
    write_samples_csv(s.req.asset_id, s.req.loop_id, d.samples, out);
    out.close();
    if (!out) {
      std::cerr << "sintonia-record: write " << *a.out << " failed\n";
      return kFileProblem;
    }
  } else {
    write_samples_csv(s.req.asset_id, s.req.loop_id, d.samples, std::cout);
  }
  std::cerr << "loss: " << loss_json(d) << "\n";
  if (a.fail_on_gaps && !d.loss.complete()) {
    std::cerr << "sintonia-record: " << d.loss.missing << " of " << d.loss.expected << " samples missing\n";
    return kFileProblem;
  }
  return kOk;
}

int cmd_dataset(const Args& a) {
  if (!a.out) throw UsageError{"dataset needs --out FILE.mcap"};
  if (!a.loop) throw UsageError{"dataset needs --loop ASSET/LOOP"};
  const auto files = files_of(a.paths);
  std::vector<sintonia::recorder::mcap::Bytes> store;
  std::map<std::string, LoopRecording> loops;
  if (int rc = load(files, store, loops); rc != kOk) return rc;
  const Selection s = selection_of(a, loops, true);
  Dataset d;
  try {
    d = extract_dataset(loops, s.req);
  } catch (const DatasetError& e) {
    std::cerr << "sintonia-record: " << e.what() << "\n";
    return kFileProblem;
  }
  IoStatus st;
  auto sink = PosixFileSink::create(*a.out, st);
  if (!sink) {
    std::cerr << "sintonia-record: " << st.error << "\n";
    return kFileProblem;
  }
  st = write_dataset_mcap(d, *sink);
  if (!st.ok) {
    std::cerr << "sintonia-record: " << st.error << "\n";
    return kFileProblem;
  }
  std::cout << loss_json(d) << "\n";
  return (a.fail_on_gaps && !d.loss.complete()) ? kFileProblem : kOk;
}

int cmd_recover(const Args& a) {
  if (a.paths.size() != 2) throw UsageError{"recover needs IN.mcap OUT.mcap"};
  std::optional<sintonia::recorder::mcap::Compression> comp;
  if (a.compression) {
    try {
      comp = sintonia::recorder::mcap::parse_compression(*a.compression, "--compression");
    } catch (const std::invalid_argument& e) {
      throw UsageError{e.what()};
    }
  }
  sintonia::recorder::mcap::Bytes in;
  std::string err;
  if (!read_file(a.paths[0], in, err)) {
    std::cerr << "sintonia-record: " << err << "\n";
    return kFileProblem;
  }
  IoStatus st;
  auto sink = PosixFileSink::create(a.paths[1], st);
  if (!sink) {
    std::cerr << "sintonia-record: " << st.error << "\n";
    return kFileProblem;
  }
  try {
    const auto r = sintonia::recorder::mcap::recover_mcap(in, *sink, comp);
    if (!r.output.ok) {
      std::cerr << "sintonia-record: " << r.output.error << "\n";
      return kFileProblem;
    }
    std::cout << a.paths[1] << ": " << r.messages << " messages from " << r.chunks_in << " intact chunks; kept "
              << r.kept_bytes << " of " << r.source_bytes << " bytes, dropped " << r.dropped_bytes
              << (r.source_complete ? " (source was already closed)" : " (" + r.source_problem + ")") << "\n";
  } catch (const std::exception& e) {
    std::cerr << "sintonia-record: " << a.paths[0] << ": " << e.what() << "\n";
    return kFileProblem;
  }
  return kOk;
}

// The commands on `app`, each filling `a`; the one given runs.
void setup(CLI::App& app, Args& a) {
  cli_args::describe(app, "sintonia-record", kSynopsis, kFooter);
  const auto command = [&](const char* name, const char* synopsis, const char* what) {
    CLI::App* c = app.add_subcommand(name, what);
    cli_args::describe(*c, "sintonia-record", synopsis);
    return c;
  };
  const auto selection = [&a](CLI::App* c, const char* out) {
    c->add_option("--loop", a.loop, "the loop; may be left out when the files hold one loop")->type_name("ASSET/LOOP");
    c->add_option("--experiment", a.experiment, "between the experiment's STARTED and FINISHED/ABORTED markers")
        ->type_name("ID");
    c->add_option("--from", a.from, "over [--from, --to], ns since the epoch")->type_name("NS");
    c->add_option("--to", a.to, "(with --from)")->type_name("NS");
    c->add_option("--out", a.out, out)->type_name("FILE");
    c->add_flag("--fail-on-gaps", a.fail_on_gaps, "exit 1 when samples are missing");
    c->add_option("PATH", a.paths, "recordings: .mcap files or directories");
  };
  CLI::App* info = command("info", "[--json] [--fail-on-gaps] PATH...",
                           "streams (topic, schema, message count, time span), chunks, compression, gaps and\n"
                           "losses recorded in the file, close state. --json prints one JSON object per line.");
  info->add_flag("--json", a.json, "one JSON object per file and line");
  info->add_flag("--fail-on-gaps", a.fail_on_gaps, "exit 1 when a file has gaps");
  info->add_option("PATH", a.paths, "recordings: .mcap files or directories");
  selection(command("export",
                    "[--loop ASSET/LOOP] [--experiment ID | --from NS --to NS]\n"
                    "                       [--out FILE.csv] [--fail-on-gaps] PATH...",
                    "the samples of one loop as CSV with a header row (asset_id,loop_id,seq,step,stamp_ns,\n"
                    "ts_s,gain_version,experiment_id,reference,measurement,control,schedule,switched_off),\n"
                    "all of them or between an experiment's markers or over [--from, --to]. Loss figures go\n"
                    "to stderr."),
            "the CSV file (default: stdout)");
  selection(command("dataset",
                    "--loop ASSET/LOOP (--experiment ID | --from NS --to NS)\n"
                    "                       --out FILE.mcap [--fail-on-gaps] PATH...",
                    "the same selection written as a small MCAP file (the tuner's dataset), loss figures\n"
                    "printed as JSON on stdout."),
            "the dataset file (required)");
  CLI::App* recover = command("recover", "[--compression none|zstd|lz4] IN.mcap OUT.mcap",
                              "rewrites a file that was never closed (crash, kill -9, power loss) into a valid closed\n"
                              "file: keeps every intact chunk, drops a torn tail, rebuilds indexes and summary.");
  recover->add_option("--compression", a.compression, "the output's chunks (default: the input's)")
      ->type_name("none|zstd|lz4");
  recover->add_option("FILE", a.paths, "IN.mcap (the torn file), then OUT.mcap (the file to write)");
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  CLI::App app(kDescription, "sintonia-record");
  setup(app, a);
  try {
    const cli_args::Wording wording{"unknown option {}", "unknown command \"{}\""};
    std::vector<std::string> args = cli_args::args_of(argc, argv);
    if (args == std::vector<std::string>{"help"}) args = {"--help"};
    if (cli_args::parse(app, args, wording, std::cout) == cli_args::Parsed::kPrinted) return kOk;
    if (app.got_subcommand("info")) return cmd_info(a);
    if (app.got_subcommand("export")) return cmd_export(a);
    if (app.got_subcommand("dataset")) return cmd_dataset(a);
    if (app.got_subcommand("recover")) return cmd_recover(a);
    std::cerr << app.help();
    return kUsage;
  } catch (const std::invalid_argument& e) {
    std::cerr << "sintonia-record: " << e.what() << "\n(see sintonia-record --help)\n";
    return kUsage;
  } catch (const UsageError& e) {
    std::cerr << "sintonia-record: " << e.message << "\n(see sintonia-record --help)\n";
    return kUsage;
  }
}
