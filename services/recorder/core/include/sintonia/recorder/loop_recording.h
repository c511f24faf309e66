// The samples and events of each loop, decoded from recording files. Pure: the files are passed
// in as bytes (whole files; the io target reads them).
#pragma once

#include <map>
#include <string>
#include <vector>

#include "sintonia/recorder/mcap_reader.h"
#include "sintonia/recorder/recording_types.h"

namespace sintonia::recorder {

/// Everything recorded for one loop, decoded, in file order.
struct LoopRecording {
  std::string asset_id;
  std::string loop_id;
  std::vector<SampleRow> samples;
  std::vector<wire::ExperimentEvent> experiments;
  std::vector<GainCommitEvent> gain_commits;
};

/// Decodes the loops found in `files`. Key "asset/loop". Closed files are read through their
/// indexes (messages in log-time order), files never closed by a linear scan (file order; a torn
/// tail is skipped).
/// Throws mcap::FormatError if a file is not MCAP, or if a message does not parse with its schema.
std::map<std::string, LoopRecording> load_loops(const std::vector<mcap::ByteView>& files);

}  // namespace sintonia::recorder
