// The design spec of `sintonia design`, resolved into a design setup: a bad spec is refused with
// an exception naming the key; nothing else may happen.
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <stdexcept>
#include <string>

#include "sintonia/tuner/spec.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
    const auto spec = sintonia::tuner::Spec::parse(in, "fuzz.spec");
    (void)sintonia::tuner::make_setup(spec);
    spec.check_all_used();
  } catch (const std::exception&) {
  }
  return 0;
}
