// The recorder's MCAP reading of a file from outside: scan, index check, indexed read, recovery.
// Each either succeeds or throws FormatError / reports a problem; none may crash or read out of
// bounds.
#include <cstddef>
#include <cstdint>
#include <stdexcept>

#include "sintonia/recorder/byte_sink.h"
#include "sintonia/recorder/mcap_reader.h"
#include "sintonia/recorder/recover.h"

namespace mcap = sintonia::recorder::mcap;

namespace {

struct Count : mcap::RecordVisitor {
  std::size_t n = 0;
  void on_message(const mcap::MessageView&) override { ++n; }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const mcap::ByteView file(data, size);
  try {
    Count scanned;
    const mcap::ScanReport report = mcap::scan_mcap(file, scanned);
    if (report.complete) (void)mcap::verify_indexes(file, report);
  } catch (const std::exception&) {
  }
  try {
    const mcap::IndexedMcap index = mcap::open_indexed(file);
    Count read;
    mcap::read_indexed(file, index, read);
  } catch (const std::exception&) {
  }
  try {
    sintonia::recorder::MemorySink out("recovered", 64u << 20);
    (void)mcap::recover_mcap(file, out);
  } catch (const std::exception&) {
  }
  return 0;
}
