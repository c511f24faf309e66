// The controller's gain-store file: decoded (or refused with StoreError), and a decoded history
// encodes to a file that decodes to the same text again. Each input is tried as it is and with
// its checksum line made right, so that the records behind the checksum are fuzzed too.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "sintonia/controller/gain_set.h"
#include "sintonia/controller/gain_store.h"
#include "sintonia/text/text.h"

namespace sc = sintonia::controller;

namespace {

void decode(std::string_view text) {
  sc::GainHistory h;
  try {
    h = sc::decode_history(text, "fuzz.gains");
  } catch (const sc::StoreError&) {
    return;
  }
  const std::string again = sc::encode_history(h);
  if (sc::encode_history(sc::decode_history(again, "fuzz.gains")) != again) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  decode(text);
  const std::size_t pos = text.rfind("\nchecksum ");
  const std::string body(text.substr(0, pos == std::string_view::npos ? text.size() : pos + 1));
  decode(body + "checksum " + sintonia::text::hex(sc::fnv1a64(body)) + "\n");
  return 0;
}
