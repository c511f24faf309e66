// Expected contents of recordings as JSON, for the independent reader (tests/mcap/check_mcap.js).
// Written from what the test published, never from reading the file back.
#pragma once

#include <string>
#include <vector>

#include "sintonia/json/json.h"
#include "sintonia/recorder/recording_types.h"

namespace sintonia::recorder::testing {

/// One expected message: topic, log time, MCAP sequence, and the decoded protobuf fields as JSON
/// (proto field names; 64-bit integers as strings, doubles read back exactly, enums by name).
struct ExpectedMessage {
  std::string topic;
  std::uint64_t log_time_ns = 0;
  json::Json fields;
};

ExpectedMessage expect_sample(const std::string& asset, const std::string& loop, const SampleRow& r);
ExpectedMessage expect_experiment(const wire::ExperimentEvent& e);
ExpectedMessage expect_gain_commit(const GainCommitEvent& g);
ExpectedMessage expect_gap(const std::string& asset, const std::string& loop, const SeqAnomaly& a,
                           std::int64_t detected_stamp_ns);

/// {"dir": dir, "min_files": n, "channels": [...4 channels of the loop...], "messages": [...]}
/// `dir` is relative to the fixture root; the reader takes every .mcap file in it.
std::string expected_loop_json(const std::string& dir, const std::string& asset, const std::string& loop,
                               std::size_t min_files, const std::vector<ExpectedMessage>& messages);

}  // namespace sintonia::recorder::testing
