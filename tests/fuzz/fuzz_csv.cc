// CSV data for `sintonia design`: a bad table is refused with an exception naming the row and
// column; nothing else may happen.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "sintonia/tuner/csv.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    (void)sintonia::tuner::parse_csv(std::string(reinterpret_cast<const char*>(data), size), "fuzz.csv", 10'000);
  } catch (const std::exception&) {
  }
  return 0;
}
