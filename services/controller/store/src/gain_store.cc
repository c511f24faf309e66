#include "sintonia/controller/gain_store.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>

#include "sintonia/text/text.h"

namespace sintonia::controller {
namespace {

using text::hex;

std::string hexfloat(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%a", v);
  return buf;
}

[[noreturn]] void io_fail(const std::filesystem::path& file, const std::string& what, int err) {
  throw StoreError(file, "gain store file '" + file.string() + "': " + what + ": " + std::strerror(err));
}

[[noreturn]] void parse_fail(const std::filesystem::path& file, std::size_t line, const std::string& what) {
  throw StoreError(file, "gain store file '" + file.string() + "' is malformed at line " + std::to_string(line) +
                             ": " + what);
}

bool parse_u64(const std::string& s, int base, std::uint64_t& out) {
  if (s.empty() || s[0] == '-' || s[0] == '+') return false;
  errno = 0;
  char* end = nullptr;
  const unsigned long long v = std::strtoull(s.c_str(), &end, base);
  if (errno != 0 || *end != '\0') return false;
  out = v;
  return true;
}

bool parse_double(const std::string& s, double& out) {
  if (s.empty()) return false;
  errno = 0;
  char* end = nullptr;
  out = std::strtod(s.c_str(), &end);
  return errno == 0 && *end == '\0' && std::isfinite(out);
}

void write_all(int fd, const std::string& data, const std::filesystem::path& file) {
  std::size_t off = 0;
  while (off < data.size()) {
    const ssize_t n = ::write(fd, data.data() + off, data.size() - off);
    if (n < 0) {
      if (errno == EINTR) continue;
      io_fail(file, "write failed", errno);
    }
    off += static_cast<std::size_t>(n);
  }
}

}  // namespace

bool storable_token(std::string_view id) {
  if (id.empty() || id.size() > kMaxRequestIdBytes) return false;
  for (const char c : id)
    if (c <= ' ' || c > '~') return false;
  return true;
}

GainHistory history_of(const GainBook& book) {
  GainHistory h;
  h.loop_id = book.spec().loop_id;
  h.controller_class = book.spec().controller_class;
  for (const auto& s : book.history()) h.sets.push_back(*s);
  h.active_version = book.active()->version;
  return h;
}

std::string encode_history(const GainHistory& h) {
  std::string out = "sintonia-gains 1\n";
  out += "loop_id " + h.loop_id + "\n";
  out += "structure " + std::string(controller_class_name(h.controller_class)) + "\n";
  out += "active " + std::to_string(h.active_version) + "\n";
  for (const GainVersion& s : h.sets) {
    out += "set " + std::to_string(s.version) + " " + std::to_string(s.rollback_of) + " " + hex(s.hash) + " " +
           std::to_string(s.values.size());
    for (std::size_t i = 0; i < s.values.size(); ++i) {
      out += " " + (i < s.names.size() ? s.names[i] : std::string("?")) + " " + hexfloat(s.values[i]);
    }
    out += "\n";
    if (storable_token(s.committed_by)) out += "by " + std::to_string(s.version) + " " + s.committed_by + "\n";
  }
  for (const AnsweredRequest& a : h.answered) out += "request " + a.request_id + " " + std::to_string(a.version) + "\n";
  out += "checksum " + hex(fnv1a64(out)) + "\n";
  return out;
}

GainHistory decode_history(std::string_view text, const std::filesystem::path& file) {
  // The checksum line covers every byte before it: a torn or edited file fails here first.
  const std::string_view marker = "checksum ";
  const std::size_t pos = text.rfind("\nchecksum ");
  if (pos == std::string_view::npos) {
    throw StoreError(file, "gain store file '" + file.string() + "' is corrupt: no checksum line (truncated?)");
  }
  const std::string_view body = text.substr(0, pos + 1);
  std::string tail(text.substr(pos + 1 + marker.size()));
  if (!tail.empty() && tail.back() == '\n') tail.pop_back();
  std::uint64_t stored = 0;
  if (tail.size() != 16 || !parse_u64(tail, 16, stored)) {
    throw StoreError(file, "gain store file '" + file.string() + "' is corrupt: malformed checksum line");
  }
  const std::uint64_t computed = fnv1a64(body);
  if (stored != computed) {
    throw StoreError(file, "gain store file '" + file.string() + "' is corrupt: checksum mismatch (stored " +
                               hex(stored) + ", computed " + hex(computed) + ")");
  }

  GainHistory h;
  std::istringstream in{std::string(body)};
  std::string line;
  std::size_t n = 0;
  bool have_loop = false, have_structure = false, have_active = false;
  while (std::getline(in, line)) {
    ++n;
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    std::string extra;
    if (n == 1) {
      std::string ver;
      ls >> ver;
      if (key != "sintonia-gains" || ver != "1" || (ls >> extra)) parse_fail(file, n, "expected 'sintonia-gains 1'");
      continue;
    }
    // loop_id, structure and active once each: a second loop_id or structure after the sets would
    // change what their hashes were checked against (found by tests/fuzz/fuzz_gain_store).
    if ((key == "loop_id" && have_loop) || (key == "structure" && have_structure) || (key == "active" && have_active)) {
      parse_fail(file, n, key + " given twice");
    }
    if (key == "loop_id") {
      if (!(ls >> h.loop_id) || (ls >> extra)) parse_fail(file, n, "expected 'loop_id <id>'");
      have_loop = true;
    } else if (key == "structure") {
      std::string name;
      if (!(ls >> name) || (ls >> extra)) parse_fail(file, n, "expected 'structure <name>'");
      try {
        h.controller_class = controller_class_from_name(name);
      } catch (const std::invalid_argument& e) {
        parse_fail(file, n, e.what());
      }
      have_structure = true;
    } else if (key == "active") {
      std::string v;
      if (!(ls >> v) || !parse_u64(v, 10, h.active_version) || (ls >> extra)) {
        parse_fail(file, n, "expected 'active <version>'");
      }
      have_active = true;
    } else if (key == "set") {
      if (!have_loop || !have_structure) parse_fail(file, n, "set before loop_id and structure");
      GainVersion s;
      s.loop_id = h.loop_id;
      s.controller_class = h.controller_class;
      std::string version, rollback, hash, count;
      std::uint64_t cnt = 0;
      if (!(ls >> version >> rollback >> hash >> count) || !parse_u64(version, 10, s.version) ||
          !parse_u64(rollback, 10, s.rollback_of) || hash.size() != 16 || !parse_u64(hash, 16, s.hash) ||
          !parse_u64(count, 10, cnt) || cnt > 4096) {
        parse_fail(file, n, "expected 'set <version> <rollback_of> <hash> <n> ...'");
      }
      for (std::uint64_t i = 0; i < cnt; ++i) {
        std::string name, value;
        double v = 0.0;
        if (!(ls >> name >> value) || !parse_double(value, v)) {
          parse_fail(file, n, "value " + std::to_string(i) + " of version " + version + " is missing or not a finite number");
        }
        s.names.push_back(name);
        s.values.push_back(v);
      }
      if (ls >> extra) parse_fail(file, n, "unexpected text after " + count + " values");
      if (gain_set_hash(s) != s.hash) {
        parse_fail(file, n, "hash of version " + version + " does not match its values (stored " + hash +
                                ", computed " + hex(gain_set_hash(s)) + ")");
      }
      if (!h.sets.empty() && s.version <= h.sets.back().version) {
        parse_fail(file, n, "versions must increase (" + version + " after " + std::to_string(h.sets.back().version) + ")");
      }
      h.sets.push_back(std::move(s));
    } else if (key == "by") {
      std::string version, who;
      std::uint64_t v = 0;
      if (!(ls >> version >> who) || !parse_u64(version, 10, v) || !storable_token(who) || (ls >> extra)) {
        parse_fail(file, n, "expected 'by <version> <identity>'");
      }
      if (h.sets.empty() || h.sets.back().version != v || !h.sets.back().committed_by.empty()) {
        parse_fail(file, n, "'by " + version + "' must follow the set line of version " + version + ", once");
      }
      h.sets.back().committed_by = who;
    } else if (key == "request") {
      AnsweredRequest a;
      std::string version;
      if (!(ls >> a.request_id >> version) || !storable_token(a.request_id) ||
          !parse_u64(version, 10, a.version) || (ls >> extra)) {
        parse_fail(file, n, "expected 'request <request id> <version>'");
      }
      if (h.answered.size() >= kAnsweredKept) parse_fail(file, n, "more than " + std::to_string(kAnsweredKept) + " request records");
      h.answered.push_back(std::move(a));
    } else {
      parse_fail(file, n, "unknown record '" + key + "'");
    }
  }
  if (!have_loop || !have_structure || !have_active || h.sets.empty()) {
    throw StoreError(file, "gain store file '" + file.string() +
                               "' is malformed: it needs loop_id, structure, active and at least one set");
  }
  bool found = false;
  for (const auto& s : h.sets) found = found || s.version == h.active_version;
  if (!found) {
    throw StoreError(file, "gain store file '" + file.string() + "' is malformed: active version " +
                               std::to_string(h.active_version) + " is not among its sets");
  }
  return h;
}

GainStore::GainStore(std::filesystem::path directory) : dir_(std::move(directory)) {
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (ec || !std::filesystem::is_directory(dir_)) {
    throw StoreError(dir_, "gain store directory '" + dir_.string() + "' cannot be created: " + ec.message());
  }
}

std::filesystem::path GainStore::path_for(std::string_view loop_id) const {
  return dir_ / (std::string(loop_id) + ".gains");
}

void GainStore::save(const GainHistory& history) const {
  const std::filesystem::path file = path_for(history.loop_id);
  const std::filesystem::path tmp = dir_ / ("." + history.loop_id + ".gains.tmp." + std::to_string(::getpid()));
  const std::string data = encode_history(history);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) io_fail(tmp, "cannot create temporary file", errno);
  try {
    write_all(fd, data, tmp);
    if (::fsync(fd) != 0) io_fail(tmp, "fsync failed", errno);
  } catch (...) {
    ::close(fd);
    ::unlink(tmp.c_str());
    throw;
  }
  if (::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    io_fail(tmp, "close failed", err);
  }
  if (::rename(tmp.c_str(), file.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    io_fail(file, "rename failed", err);
  }
  // The rename is durable only once the directory entry is on disk.
  const int dfd = ::open(dir_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd < 0) io_fail(dir_, "cannot open directory for fsync", errno);
  const int rc = ::fsync(dfd);
  const int err = errno;
  ::close(dfd);
  if (rc != 0) io_fail(dir_, "directory fsync failed", err);
}

std::optional<GainHistory> GainStore::load(std::string_view loop_id) const {
  const std::filesystem::path file = path_for(loop_id);
  // Read with POSIX calls so that errno reliably explains a failure.
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    if (errno == ENOENT) return std::nullopt;
    io_fail(file, "cannot open", errno);
  }
  std::string text;
  char buf[65536];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      io_fail(file, "read failed", err);
    }
    if (n == 0) break;
    text.append(buf, static_cast<std::size_t>(n));
  }
  ::close(fd);
  GainHistory h = decode_history(text, file);
  if (h.loop_id != loop_id) {
    throw StoreError(file, "gain store file '" + file.string() + "' holds loop '" + h.loop_id + "', expected '" +
                               std::string(loop_id) + "'");
  }
  return h;
}

bool GainStore::restore(GainBook& book, std::vector<AnsweredRequest>* answered) const {
  const std::string prefix = "." + book.spec().loop_id + ".gains.tmp.";
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir_, ec)) {
    if (e.path().filename().string().rfind(prefix, 0) == 0) std::filesystem::remove(e.path(), ec);
  }
  const auto h = load(book.spec().loop_id);
  if (!h) return false;
  const std::filesystem::path file = path_for(book.spec().loop_id);
  if (h->controller_class != book.spec().controller_class) {
    throw StoreError(file, "gain store file '" + file.string() + "' holds structure " +
                               std::string(controller_class_name(h->controller_class)) + ", the loop declares " +
                               std::string(controller_class_name(book.spec().controller_class)));
  }
  const GainStatus s = book.restore(h->sets, h->active_version);
  if (!s.ok()) {
    throw StoreError(file, "gain store file '" + file.string() + "' does not fit loop '" + book.spec().loop_id +
                               "': " + s.message);
  }
  if (answered) *answered = h->answered;
  return true;
}

}  // namespace sintonia::controller
