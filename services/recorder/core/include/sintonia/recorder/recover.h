// Rebuilding a file that was never closed (writer killed, power lost) into a valid closed MCAP.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "sintonia/recorder/byte_sink.h"
#include "sintonia/recorder/mcap_reader.h"
#include "sintonia/recorder/mcap_writer.h"

namespace sintonia::recorder::mcap {

struct RecoverReport {
  bool source_complete = false;       // the input was already a valid closed file
  std::string source_problem;         // why the scan of the input stopped ("" if complete)
  std::uint64_t source_bytes = 0;
  std::uint64_t kept_bytes = 0;       // input bytes up to the last intact record
  std::uint64_t dropped_bytes = 0;    // torn tail: source_bytes - kept_bytes (0 if complete)
  std::uint64_t messages = 0;         // messages written to the output
  std::uint64_t chunks_in = 0;        // intact chunks read from the input
  std::uint64_t schemas = 0;
  std::uint64_t channels = 0;
  std::uint64_t metadata = 0;
  IoStatus output;                    // outcome of writing the output
};

/// Reads every intact record of `in` (schemas, channels, messages of chunks whose CRC holds,
/// metadata), skipping a torn final record/chunk, and writes them through a fresh McapWriter to
/// `out` with the same schema and channel ids, message sequence numbers and times. The output gets
/// new chunks, message indexes, a summary, and a Metadata record "sintonia.recovery" stating the
/// source size, the bytes dropped and the reason. Compression: `compression` if given, else the
/// input's first chunk compression.
/// Throws FormatError if `in` is not MCAP at all (no magic/Header), std::invalid_argument on bad
/// writer options.
RecoverReport recover_mcap(ByteView in, ByteSink& out, std::optional<Compression> compression = {},
                           WriterOptions options = {});

}  // namespace sintonia::recorder::mcap
