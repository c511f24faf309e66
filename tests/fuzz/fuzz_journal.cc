// The tuner's job journal as found at restart: parsed, replayed, and every record that parses
// encodes back to itself.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "sintonia/tuner/journal_file.h"
#include "sintonia/tuner/journal_replay.h"

namespace tu = sintonia::tuner;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const tu::JournalContents c = tu::parse_journal(std::string_view(reinterpret_cast<const char*>(data), size));
  std::uint64_t next_seq = 1;
  for (const auto& r : c.records) {
    if (tu::parse_journal(tu::encode_journal_record(r)).records != std::vector<tu::JournalRecord>{r}) std::abort();
    if (r.seq < UINT64_MAX) next_seq = std::max(next_seq, r.seq + 1);
  }
  (void)tu::replay_journal(c.records, next_seq);
  return 0;
}
