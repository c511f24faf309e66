#include "sintonia/recorder/dataset_export.h"

#include <cinttypes>
#include <cstdio>

#include "sintonia/recorder/loop_file.h"

namespace sintonia::recorder {

using mcap::ByteView;

void write_samples_csv(const std::string& asset_id, const std::string& loop_id,
                       const std::vector<SampleRow>& rows, std::ostream& out) {
  out << "asset_id,loop_id,seq,step,stamp_ns,ts_s,gain_version,experiment_id,reference,measurement,"
         "control,schedule,switched_off\n";
  char b[512];
  for (const auto& r : rows) {
    std::string exp = r.experiment_id;
    if (exp.find_first_of(",\"\n") != std::string::npos) {
      std::string e = "\"";
      for (char c : exp) e += (c == '"') ? std::string("\"\"") : std::string(1, c);
      exp = e + "\"";
    }
    std::snprintf(b, sizeof b, "%" PRIu64 ",%" PRId64 ",%" PRId64 ",%.17g,%" PRIu64 ",", r.seq, r.step,
                  r.stamp_ns, r.ts_s, r.gain_version);
    out << asset_id << ',' << loop_id << ',' << b << exp;
    std::snprintf(b, sizeof b, ",%.17g,%.17g,%.17g,%.17g,%d\n", r.reference, r.measurement, r.control,
                  r.schedule, r.switched_off ? 1 : 0);
    out << b;
  }
}

DatasetReply answer_dataset_request(const std::vector<ByteView>& files, const DatasetRequest& req,
                                    ByteSink& out) {
  DatasetReply r;
  try {
    const Dataset d = extract_dataset(load_loops(files), req);
    r.outcome = d.outcome;
    r.start_ns = d.start_ns;
    r.end_ns = d.end_ns;
    r.loss = d.loss;
    const IoStatus st = write_dataset_mcap(d, out);
    if (!st.ok) {
      r.error = st.error;
      return r;
    }
    r.ok = true;
  } catch (const std::exception& e) {
    r.error = e.what();
  }
  return r;
}

IoStatus write_dataset_mcap(const Dataset& d, ByteSink& sink, mcap::WriterOptions options) {
  LoopFile f(sink, d.request.asset_id, d.request.loop_id, std::move(options));
  for (const auto& g : d.gain_commits) f.write_gain_commit(g);
  for (const auto& m : d.markers) f.write_experiment(m);
  for (const auto& s : d.samples) f.write_sample(s);
  std::string gaps;
  for (const auto& g : d.loss.gaps) {
    gaps += (gaps.empty() ? "" : ",") + std::to_string(g.first_seq) + ":" + std::to_string(g.count);
  }
  f.writer().add_metadata("sintonia.dataset",
                          {{"asset_id", d.request.asset_id},
                           {"loop_id", d.request.loop_id},
                           {"experiment_id", d.request.experiment_id},
                           {"from_ns", std::to_string(d.request.from_ns)},
                           {"to_ns", std::to_string(d.request.to_ns)},
                           {"outcome", d.outcome},
                           {"expected", std::to_string(d.loss.expected)},
                           {"received", std::to_string(d.loss.received)},
                           {"missing", std::to_string(d.loss.missing)},
                           {"duplicates", std::to_string(d.loss.duplicates)},
                           {"gaps", gaps}});
  return f.writer().close();
}

}  // namespace sintonia::recorder
