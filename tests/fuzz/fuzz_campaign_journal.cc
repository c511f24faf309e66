// The journal of `sintonia campaign`: a bad line is refused with an exception naming it, and a
// journal that parses resumes a campaign (its plan from the journal's records); nothing else may
// happen.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "sintonia/campaign/campaign.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace cp = sintonia::tuner::campaign;
  try {
    const cp::Journal j = cp::parse_journal(std::string(reinterpret_cast<const char*>(data), size));
    cp::Settings s;
    s.id = "fuzz";
    s.assets = {"a1", "a2", "a3", "a4"};
    s.wave_size = 2;
    s.loops = {"rate"};
    const cp::Campaign c(s, j);
    (void)cp::report_markdown(c);
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
