#pragma once
// The fleet configuration file both daemons read (deploy/fleet/*.conf), in the format of
// sintonia/config/config_file.h with sections:
//
//   [plant quad-1]              a section: its type and one or more ids
//   kind = quadcopter           key = value
//
// Section types: `plant <asset>` (read by plantsim), `asset <asset>` and `loop <asset> <loop>`
// (read by the controller); each daemon ignores the others' sections. Every key of a section a
// daemon reads must be used by it: an unknown key is an error naming the file, line and key.
#include <string>

#include "sintonia/config/config_file.h"

namespace sintonia::fleet {

using config::ConfigError;
using config::Section;
using FleetFile = config::ConfigFile;

// Reads and tokenises the file (config::read_config_file with sections). Throws ConfigError
// naming the file or the line.
FleetFile read_fleet_file(const std::string& path);
// The same from text (for tests); `path` names it in errors.
FleetFile parse_fleet_text(const std::string& text, const std::string& path);

}  // namespace sintonia::fleet
