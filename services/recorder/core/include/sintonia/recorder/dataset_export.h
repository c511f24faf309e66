// Exporting recorded samples: CSV, and a dataset as a small MCAP file (the recorder's answer to
// a dataset request).
#pragma once

#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

#include "sintonia/recorder/byte_sink.h"
#include "sintonia/recorder/dataset.h"
#include "sintonia/recorder/mcap_reader.h"
#include "sintonia/recorder/mcap_writer.h"
#include "sintonia/recorder/recording_types.h"

namespace sintonia::recorder {

/// CSV with a header row: asset_id,loop_id,seq,step,stamp_ns,ts_s,gain_version,experiment_id,
/// reference,measurement,control,schedule,switched_off (0/1). Doubles printed with 17 significant
/// digits (exact).
void write_samples_csv(const std::string& asset_id, const std::string& loop_id,
                       const std::vector<SampleRow>& rows, std::ostream& out);

/// The recorder's answer to a dataset request (see README.md, "Datasets on demand").
struct DatasetReply {
  bool ok = false;
  std::string error;       // why not (unknown loop or experiment, no end marker, I/O), when !ok
  std::string outcome;     // FINISHED / ABORTED / "" (time range)
  std::int64_t start_ns = 0;
  std::int64_t end_ns = 0;
  LossFigures loss;        // the tuner refuses the dataset when !loss.complete()
};

/// Extracts the dataset of `req` from a loop's recording files (closed or still being written)
/// and writes it as an MCAP file to `out` (write_dataset_mcap). Never throws for bad requests or
/// bad files: the reply says why.
DatasetReply answer_dataset_request(const std::vector<mcap::ByteView>& files, const DatasetRequest& req,
                                    ByteSink& out);

/// Writes a dataset as a small MCAP file of the loop's four channels, plus a Metadata record
/// "sintonia.dataset" with the request and the loss figures (expected, received, missing,
/// duplicates, gaps as "first:count,...").
IoStatus write_dataset_mcap(const Dataset& d, ByteSink& sink, mcap::WriterOptions options = {});

}  // namespace sintonia::recorder
