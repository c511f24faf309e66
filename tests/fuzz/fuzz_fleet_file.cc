// The fleet file, and what the controller and plantsim build from it: a bad file is refused with
// an exception naming file, line and key; nothing else may happen.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "sintonia/controller/controller_config.h"
#include "sintonia/fleet/fleet_file.h"
#include "sintonia/plantsim/plant_node.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const auto file = sintonia::fleet::parse_fleet_text(std::string(reinterpret_cast<const char*>(data), size), "fuzz.conf");
    (void)sintonia::plantsim::plant_specs_from(file);
    (void)sintonia::controller::controller_assets_from(file);
  } catch (const std::exception&) {
  }
  return 0;
}
