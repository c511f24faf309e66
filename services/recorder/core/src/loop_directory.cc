#include "sintonia/recorder/loop_directory.h"

#include <algorithm>
#include <exception>

namespace sintonia::recorder {

std::string QuarantinedFile::warning() const {
  if (moved_to.empty()) return "could not quarantine " + path + ": " + reason;
  return "quarantined " + path + " as " + moved_to + ": " + reason;
}

IoStatus list_recordings(FileSystem& fs, const std::string& dir, std::vector<std::string>& paths) {
  paths.clear();
  std::vector<std::string> names;
  const IoStatus st = fs.list(dir, names);
  if (!st.ok) return st;
  std::sort(names.begin(), names.end());
  for (const auto& n : names) {
    if (n.size() > 5 && n.compare(n.size() - 5, 5, ".mcap") == 0) paths.push_back(dir + "/" + n);
  }
  return IoStatus::Ok();
}

std::string read_recording(mcap::ByteView file, std::map<std::string, LoopRecording>& loops) {
  try {
    loops = load_loops({file});
    return "";
  } catch (const std::exception& e) {
    // Any failure to decode (a bad record, a length beyond the file, an allocation it asks for)
    // is the file's, not the reader's.
    loops.clear();
    return e.what();
  }
}

QuarantinedFile quarantine(FileSystem& fs, const std::string& path, std::string reason) {
  QuarantinedFile q{path, path + kQuarantineSuffix, std::move(reason)};
  if (const IoStatus st = fs.rename(path, q.moved_to); !st.ok) {
    q.moved_to.clear();
    q.reason += "; and " + st.error;
  }
  return q;
}

std::vector<mcap::ByteView> LoopFiles::views() const {
  std::vector<mcap::ByteView> out;
  for (const auto& c : contents) out.emplace_back(c);
  return out;
}

LoopFiles read_loop_files(FileSystem& fs, const std::string& loop_dir, const std::string& open_file) {
  LoopFiles out;
  std::vector<std::string> paths;
  if (const IoStatus st = list_recordings(fs, loop_dir, paths); !st.ok) {
    out.error = st.error;
    return out;
  }
  std::map<std::string, LoopRecording> loops;
  for (const auto& p : paths) {
    mcap::Bytes bytes;
    if (const IoStatus st = fs.read(p, bytes); !st.ok) {
      out.quarantined.push_back(quarantine(fs, p, st.error));
      continue;
    }
    if (std::string problem = read_recording(bytes, loops); !problem.empty()) {
      if (p != open_file) out.quarantined.push_back(quarantine(fs, p, std::move(problem)));
      continue;
    }
    out.paths.push_back(p);
    out.contents.push_back(std::move(bytes));
  }
  return out;
}

}  // namespace sintonia::recorder
