#pragma once
// Durable store of a loop's committed gain history (one file per loop).
//
// save() writes the whole history atomically: a temporary file in the same directory, fsync,
// rename over the old file, fsync of the directory. A crash at any point leaves either the old
// file or the new one, never a mix. Staged (uncommitted) sets are never written, so they are
// gone after a restart.
//
// File format (text, UTF-8, one record per line; values as C99 hex floats so they round-trip
// exactly):
//   sintonia-gains 1
//   loop_id <id>
//   structure <p|pi|pid|linear_tf|resonant|lpv_pid|feedback_gain>
//   active <version>
//   set <version> <rollback_of> <hash, 16 hex digits> <n> <name_1> <value_1> ... <name_n> <value_n>
//   ... (one set line per committed version, oldest first)
//   by <version> <identity>   who committed that version (after its set line; none for version 1,
//                             nor in files written before they existed)
//   request <request id> <version>   a commit or rollback request answered with that version
//   ... (the last kAnsweredKept of them, oldest first; none in files written before they existed)
//   checksum <16 hex digits>   FNV-1a 64 of every byte before this line
//
// Errors are thrown as StoreError whose message names the file (and the line for parse errors).

#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "sintonia/controller/gain_book.h"
#include "sintonia/controller/gain_set.h"

namespace sintonia::controller {

class StoreError : public std::runtime_error {
 public:
  StoreError(std::filesystem::path file, const std::string& what)
      : std::runtime_error(what), file_(std::move(file)) {}
  const std::filesystem::path& file() const noexcept { return file_; }

 private:
  std::filesystem::path file_;
};

// A commit or rollback request the loop carried out, and the version it made active: persisted
// with that version in the same atomic write, so that the request resent after a crash gets the
// same answer instead of a refusal.
struct AnsweredRequest {
  std::string request_id;  // a token of 1..kMaxRequestIdBytes printable, non-space ASCII bytes
  std::uint64_t version = 0;
  bool operator==(const AnsweredRequest&) const = default;
};
inline constexpr std::size_t kAnsweredKept = 256;
inline constexpr std::size_t kMaxRequestIdBytes = 128;
// Whether `id` can be stored as a token of the file (a request id, a committer identity).
bool storable_token(std::string_view id);

// What is persisted for one loop.
struct GainHistory {
  std::string loop_id;
  ControllerClass controller_class = ControllerClass::CTRL_P;
  std::vector<GainVersion> sets;  // committed sets, oldest first
  std::uint64_t active_version = 0;
  std::vector<AnsweredRequest> answered;  // oldest first, at most kAnsweredKept
};

// The persistable content of a book (its committed history and active version).
GainHistory history_of(const GainBook& book);

// Text of the file for a history (exposed for tests).
std::string encode_history(const GainHistory& history);
// Parses a file's text. Throws StoreError naming `file` and the line on any malformed record,
// a checksum mismatch, or a set whose hash does not match its content.
GainHistory decode_history(std::string_view text, const std::filesystem::path& file);

class GainStore {
 public:
  // Throws StoreError if the directory does not exist and cannot be created.
  explicit GainStore(std::filesystem::path directory);

  // <directory>/<loop_id>.gains
  std::filesystem::path path_for(std::string_view loop_id) const;

  // Atomically replaces the loop's file. Throws StoreError naming the file on any I/O failure
  // (the old file is then untouched).
  void save(const GainHistory& history) const;
  void save(const GainBook& book) const { save(history_of(book)); }

  // The loop's history, or nullopt when it has no file. Throws StoreError naming the file when
  // it is unreadable, malformed or corrupt.
  std::optional<GainHistory> load(std::string_view loop_id) const;

  // Loads the loop's file into the book, after deleting temporary files a killed writer of this
  // loop left behind (".<loop_id>.gains.tmp.*"; the loop's store has one owner process).
  // Returns false when there is no file (book untouched). `answered`, when given, receives the
  // file's answered requests.
  // Throws StoreError naming the file when the file is corrupt or does not fit the book's
  // declaration (book untouched).
  bool restore(GainBook& book, std::vector<AnsweredRequest>* answered = nullptr) const;

  const std::filesystem::path& directory() const noexcept { return dir_; }

 private:
  std::filesystem::path dir_;
};

}  // namespace sintonia::controller
