#pragma once
// The job journal on disk: JournalRecords as sintonia.journal.JobRecord protobuf messages, each
// preceded by its length as a base-128 varint (protobuf's length-delimited framing), appended
// with write(2) and made durable with fsync(2) before append() returns.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "sintonia/tuner/job_types.h"

namespace sintonia::tuner {

/// The framed bytes of one record (varint length + message).
std::string encode_journal_record(const JournalRecord& r);

struct JournalContents {
  std::vector<JournalRecord> records;
  std::size_t valid_bytes = 0;  // bytes up to the end of the last complete record
  bool torn_tail = false;       // bytes after it: a torn (partially written) last record
};

/// Parses framed records until the end or the first incomplete/unparsable one (a torn tail: a
/// crash during the last write); never throws on data.
JournalContents parse_journal(std::string_view bytes);

/// Reads a journal file; a missing file is an empty journal. Throws std::runtime_error naming the
/// path on an I/O error.
JournalContents read_journal(const std::string& path);

class JournalWriter {
 public:
  /// Opens (creating) path for appending; a torn tail left by a crash is truncated first, so new
  /// records follow the last complete one. Throws std::runtime_error naming the path and errno.
  explicit JournalWriter(const std::string& path);
  ~JournalWriter();
  JournalWriter(const JournalWriter&) = delete;
  JournalWriter& operator=(const JournalWriter&) = delete;
  /// Appends and fsyncs. Throws std::runtime_error on a short write or an fsync failure.
  void append(const JournalRecord& r);
  /// What the constructor found: the records already in the file.
  const JournalContents& existing() const { return existing_; }

 private:
  std::string path_;
  int fd_ = -1;
  JournalContents existing_;
};

}  // namespace sintonia::tuner
