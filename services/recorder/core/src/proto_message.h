// A recorded message decoded with its protobuf schema (inspection.cc, loop_recording.cc).
#pragma once

#include <string>

#include "sintonia/recorder/mcap_reader.h"

namespace sintonia::recorder {

/// Throws mcap::FormatError naming the topic and the type when the message does not parse.
template <typename Proto>
Proto parse_proto(const mcap::MessageView& m, const std::string& topic) {
  Proto p;
  if (!p.ParseFromArray(m.data.data(), static_cast<int>(m.data.size()))) {
    throw mcap::FormatError("message on " + topic + " does not parse as " + Proto::descriptor()->full_name());
  }
  return p;
}

}  // namespace sintonia::recorder
