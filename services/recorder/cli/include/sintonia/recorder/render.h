// The renderings of `sintonia-record info`: a recording's inspection (inspection.h) as text for
// people and as one JSON object for scripts.
#pragma once

#include <string>

#include "sintonia/recorder/inspection.h"

namespace sintonia::recorder {

/// Several lines: state, profile, size, chunks, messages, time span, streams, gaps, metadata.
std::string info_text(const std::string& path, const FileInfo& info);
/// One JSON object (no newline) with the same content, times in ns.
std::string info_json(const std::string& path, const FileInfo& info);

}  // namespace sintonia::recorder
