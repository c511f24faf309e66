#include "sintonia/fleet/fleet_file.h"

namespace sintonia::fleet {

FleetFile read_fleet_file(const std::string& path) { return config::read_config_file(path, {}); }

FleetFile parse_fleet_text(const std::string& text, const std::string& path) {
  return config::parse_config_text(text, path, {});
}

}  // namespace sintonia::fleet
