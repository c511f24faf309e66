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

#include "sintonia/json/json.h"
#include "sintonia/recorder/posix_file.h"
#include "sintonia/recorder/recorder.h"
#include "sintonia/recorder/recording_reader.h"
#include "sintonia/recorder/recover.h"
#include "sintonia/recorder/render.h"

namespace {

using namespace sintonia::recorder;

constexpr int kOk = 0;
constexpr int kFileProblem = 1;
constexpr int kUsage = 2;

const char* kHelp = R"(sintonia-record - inspect, export and repair Sintonia recordings (MCAP)

Usage:
  sintonia-record info [--json] [--fail-on-gaps] PATH...
  sintonia-record export [--loop ASSET/LOOP] [--experiment ID | --from NS --to NS]
                         [--out FILE.csv] [--fail-on-gaps] PATH...
  sintonia-record dataset --loop ASSET/LOOP (--experiment ID | --from NS --to NS)
                          --out FILE.mcap [--fail-on-gaps] PATH...
  sintonia-record recover [--compression none|zstd|lz4] IN.mcap OUT.mcap
  sintonia-record --help

PATH is an .mcap file or a directory (searched recursively for *.mcap, in name order).
A loop's files are <dir>/<asset>/<loop>/<start_ns>_<index>.mcap.

Commands:
  info     streams (topic, schema, message count, time span), chunks, compression, gaps and
           losses recorded in the file, close state. --json prints one JSON object per line.
  export   the samples of one loop as CSV with a header row (asset_id,loop_id,seq,step,stamp_ns,
           ts_s,gain_version,experiment_id,reference,measurement,control,schedule,switched_off),
           all of them or
           between an experiment's STARTED and FINISHED/ABORTED markers or over [--from, --to]
           (ns since the epoch). Loss figures go to stderr. --loop may be left out when the files
           hold one loop.
  dataset  the same selection written as a small MCAP file (the tuner's dataset), loss figures
           printed as JSON on stdout.
  recover  rewrites a file that was never closed (crash, kill -9, power loss) into a valid closed
           file: keeps every intact chunk, drops a torn tail, rebuilds indexes and summary.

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

void collect(const std::string& path, std::vector<std::string>& out) {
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
    for (const auto& n : names) {
      const std::string p = path + "/" + n;
      struct stat s2 {};
      if (::stat(p.c_str(), &s2) == 0 && S_ISDIR(s2.st_mode)) {
        collect(p, out);
      } else if (n.size() > 5 && n.substr(n.size() - 5) == ".mcap") {
        out.push_back(p);
      }
    }
    return;
  }
  out.push_back(path);  // a missing file is reported when read
}

struct Args {
  std::vector<std::string> positional;
  std::map<std::string, std::string> values;
  std::map<std::string, bool> flags;
};

Args parse(int argc, char** argv, int from, const std::vector<std::string>& value_opts,
           const std::vector<std::string>& flag_opts) {
  Args a;
  for (int i = from; i < argc; ++i) {
    const std::string s = argv[i];
    if (s.rfind("--", 0) == 0) {
      if (std::find(flag_opts.begin(), flag_opts.end(), s) != flag_opts.end()) {
        a.flags[s] = true;
      } else if (std::find(value_opts.begin(), value_opts.end(), s) != value_opts.end()) {
        if (i + 1 >= argc) throw UsageError{s + " needs a value"};
        a.values[s] = argv[++i];
      } else {
        throw UsageError{"unknown option " + s};
      }
    } else {
      a.positional.push_back(s);
    }
  }
  return a;
}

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

std::vector<std::string> files_of(const std::vector<std::string>& paths) {
  if (paths.empty()) throw UsageError{"no PATH given"};
  std::vector<std::string> files;
  for (const auto& p : paths) collect(p, files);
  if (files.empty()) throw UsageError{"no .mcap files under the given paths"};
  return files;
}

int cmd_info(int argc, char** argv) {
  const Args a = parse(argc, argv, 2, {}, {"--json", "--fail-on-gaps"});
  int rc = kOk;
  for (const auto& f : files_of(a.positional)) {
    sintonia::recorder::mcap::Bytes bytes;
    std::string err;
    if (!read_file(f, bytes, err)) {
      std::cerr << "sintonia-record: " << err << "\n";
      rc = kFileProblem;
      continue;
    }
    try {
      const FileInfo info = inspect_file(bytes);
      std::cout << (a.flags.count("--json") ? info_json(f, info) + "\n" : info_text(f, info) + "\n");
      if (!info.scan.complete || !info.index_problem.empty()) rc = kFileProblem;
      if (a.flags.count("--fail-on-gaps") && info.has_gaps()) rc = kFileProblem;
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
  if (a.values.count("--loop")) {
    loop = a.values.at("--loop");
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
  const bool exp = a.values.count("--experiment") != 0;
  const bool from = a.values.count("--from") != 0;
  const bool to = a.values.count("--to") != 0;
  if (exp && (from || to)) throw UsageError{"give --experiment or --from/--to, not both"};
  if (from != to) throw UsageError{"--from and --to go together"};
  if (exp) {
    s.req.experiment_id = a.values.at("--experiment");
  } else if (from) {
    s.req.from_ns = parse_ns("--from", a.values.at("--from"));
    s.req.to_ns = parse_ns("--to", a.values.at("--to"));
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

int cmd_export(int argc, char** argv) {
  const Args a = parse(argc, argv, 2, {"--loop", "--experiment", "--from", "--to", "--out"}, {"--fail-on-gaps"});
  const auto files = files_of(a.positional);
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
  if (a.values.count("--out")) {
    std::ofstream out(a.values.at("--out"));
    if (!out) {
      std::cerr << "sintonia-record: cannot write " << a.values.at("--out") << "\n";
      return kFileProblem;
    }
    write_samples_csv(s.req.asset_id, s.req.loop_id, d.samples, out);
    out.close();
    if (!out) {
      std::cerr << "sintonia-record: write " << a.values.at("--out") << " failed\n";
      return kFileProblem;
    }
  } else {
    write_samples_csv(s.req.asset_id, s.req.loop_id, d.samples, std::cout);
  }
  std::cerr << "loss: " << loss_json(d) << "\n";
  if (a.flags.count("--fail-on-gaps") && !d.loss.complete()) {
    std::cerr << "sintonia-record: " << d.loss.missing << " of " << d.loss.expected << " samples missing\n";
    return kFileProblem;
  }
  return kOk;
}

int cmd_dataset(int argc, char** argv) {
  const Args a = parse(argc, argv, 2, {"--loop", "--experiment", "--from", "--to", "--out"}, {"--fail-on-gaps"});
  if (!a.values.count("--out")) throw UsageError{"dataset needs --out FILE.mcap"};
  if (!a.values.count("--loop")) throw UsageError{"dataset needs --loop ASSET/LOOP"};
  const auto files = files_of(a.positional);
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
  auto sink = PosixFileSink::create(a.values.at("--out"), st);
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
  return (a.flags.count("--fail-on-gaps") && !d.loss.complete()) ? kFileProblem : kOk;
}

int cmd_recover(int argc, char** argv) {
  const Args a = parse(argc, argv, 2, {"--compression"}, {});
  if (a.positional.size() != 2) throw UsageError{"recover needs IN.mcap OUT.mcap"};
  std::optional<sintonia::recorder::mcap::Compression> comp;
  if (a.values.count("--compression")) {
    try {
      comp = sintonia::recorder::mcap::parse_compression(a.values.at("--compression"), "--compression");
    } catch (const std::invalid_argument& e) {
      throw UsageError{e.what()};
    }
  }
  sintonia::recorder::mcap::Bytes in;
  std::string err;
  if (!read_file(a.positional[0], in, err)) {
    std::cerr << "sintonia-record: " << err << "\n";
    return kFileProblem;
  }
  IoStatus st;
  auto sink = PosixFileSink::create(a.positional[1], st);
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
    std::cout << a.positional[1] << ": " << r.messages << " messages from " << r.chunks_in << " intact chunks; kept "
              << r.kept_bytes << " of " << r.source_bytes << " bytes, dropped " << r.dropped_bytes
              << (r.source_complete ? " (source was already closed)" : " (" + r.source_problem + ")") << "\n";
  } catch (const std::exception& e) {
    std::cerr << "sintonia-record: " << a.positional[0] << ": " << e.what() << "\n";
    return kFileProblem;
  }
  return kOk;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << kHelp;
    return kUsage;
  }
  const std::string cmd = argv[1];
  try {
    if (cmd == "--help" || cmd == "-h" || cmd == "help") {
      std::cout << kHelp;
      return kOk;
    }
    for (int i = 2; i < argc; ++i) {
      if (std::string(argv[i]) == "--help") {
        std::cout << kHelp;
        return kOk;
      }
    }
    if (cmd == "info") return cmd_info(argc, argv);
    if (cmd == "export") return cmd_export(argc, argv);
    if (cmd == "dataset") return cmd_dataset(argc, argv);
    if (cmd == "recover") return cmd_recover(argc, argv);
    throw UsageError{"unknown command \"" + cmd + "\""};
  } catch (const UsageError& e) {
    std::cerr << "sintonia-record: " << e.message << "\n(see sintonia-record --help)\n";
    return kUsage;
  }
}
