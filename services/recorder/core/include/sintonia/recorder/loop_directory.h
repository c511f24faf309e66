// A loop's directory of recordings, read as untrusted input: the files that parse, in time order,
// and those that do not moved aside ("quarantined") so that they never block a dataset. Pure:
// files are reached through the FileSystem interface (POSIX in the io target, in memory in tests).
#pragma once

#include <map>
#include <string>
#include <vector>

#include "sintonia/recorder/loop_recording.h"
#include "sintonia/recorder/mcap_reader.h"
#include "sintonia/recorder/recorder.h"

namespace sintonia::recorder {

/// A quarantined recording is renamed <name>.mcap.quarantined, beside the loop's other files:
/// readers that look for *.mcap skip it, and `sintonia-record info` lists it with its reason.
inline constexpr const char* kQuarantineSuffix = ".quarantined";

/// A recording moved aside because it does not parse.
struct QuarantinedFile {
  std::string path;      // where it was
  std::string moved_to;  // path + kQuarantineSuffix ("" if the rename failed)
  std::string reason;    // why it does not parse (and why it could not be moved, if so)
  /// One line for the log: "quarantined P as P.quarantined: REASON".
  std::string warning() const;
};

/// The paths of the *.mcap files in `dir`, sorted by name: <start_ns>_<index>.mcap sorts in time
/// order. A directory that does not exist has none (ok); any other listing error fails.
IoStatus list_recordings(FileSystem& fs, const std::string& dir, std::vector<std::string>& paths);

/// Decodes one recording file (closed, or torn: its intact part) as load_loops does. Returns ""
/// and fills `loops`, or the reason it does not parse (e.g. "not an MCAP file: missing leading
/// magic"); never throws for bad bytes.
std::string read_recording(mcap::ByteView file, std::map<std::string, LoopRecording>& loops);

/// Renames `path` to path + kQuarantineSuffix.
QuarantinedFile quarantine(FileSystem& fs, const std::string& path, std::string reason);

/// A loop's readable recordings, oldest first, with their bytes.
struct LoopFiles {
  std::vector<std::string> paths;
  std::vector<mcap::Bytes> contents;           // contents[i] is paths[i]
  std::vector<QuarantinedFile> quarantined;    // files left out, each moved aside
  std::string error;                           // the directory could not be listed ("" = ok)
  std::vector<mcap::ByteView> views() const;   // of contents, for load_loops / answer_dataset_request
};

/// Reads every *.mcap file of `loop_dir` (<output_dir>/<asset_id>/<loop_id>). A file that cannot
/// be read or does not parse (read_recording) is quarantined and left out, so one bad file never
/// blocks the loop's datasets; `open_file`, the file a writer is filling (it may be caught before
/// its header is out), is only left out. Cost: each file is read and decoded once.
LoopFiles read_loop_files(FileSystem& fs, const std::string& loop_dir, const std::string& open_file = "");

}  // namespace sintonia::recorder
