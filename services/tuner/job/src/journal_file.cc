#include "sintonia/tuner/journal_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "journal.pb.h"

namespace sintonia::tuner {
namespace {

journal::JobRecord to_proto(const JournalRecord& r) {
  journal::JobRecord p;
  p.set_seq(r.seq);
  p.set_job_id(r.job_id);
  p.set_requester(r.requester);
  p.set_asset_id(r.asset_id);
  p.set_recipe(r.recipe);
  for (const auto& l : r.loop_ids) p.add_loop_ids(l);
  p.set_policy(static_cast<journal::ApplyPolicy>(r.policy));
  p.set_phase(static_cast<journal::JobPhase>(r.phase));
  p.set_step(r.step);
  for (const auto& l : r.loops) {
    auto* q = p.add_loops();
    q->set_loop_id(l.loop_id);
    q->set_pre_job_version(l.pre_job_version);
    q->set_committed_version(l.committed_version);
    q->set_gain_command_in_flight(l.gain_command_in_flight);
    q->set_commit_in_flight_version(l.commit_in_flight_version);
  }
  p.set_experiment_in_flight(r.experiment_in_flight);
  p.set_experiment_loop_id(r.experiment_loop_id);
  p.set_final(r.final);
  p.set_reason(r.reason);
  p.set_request_id(r.request_id);
  return p;
}

JournalRecord from_proto(const journal::JobRecord& p) {
  JournalRecord r;
  r.seq = p.seq();
  r.job_id = p.job_id();
  r.requester = p.requester();
  r.asset_id = p.asset_id();
  r.recipe = p.recipe();
  r.loop_ids.assign(p.loop_ids().begin(), p.loop_ids().end());
  r.policy = static_cast<wire::ApplyPolicy>(p.policy());
  r.phase = static_cast<wire::JobPhase>(p.phase());
  r.step = p.step();
  for (const auto& q : p.loops())
    r.loops.push_back(
        {q.loop_id(), q.pre_job_version(), q.committed_version(), q.gain_command_in_flight(), q.commit_in_flight_version()});
  r.experiment_in_flight = p.experiment_in_flight();
  r.experiment_loop_id = p.experiment_loop_id();
  r.final = p.final();
  r.reason = p.reason();
  r.request_id = p.request_id();
  return r;
}

std::runtime_error io_error(const std::string& what, const std::string& path) {
  return std::runtime_error(what + " '" + path + "': " + std::strerror(errno));
}

}  // namespace

std::string encode_journal_record(const JournalRecord& r) {
  const std::string body = to_proto(r).SerializeAsString();
  std::string out;
  std::uint64_t n = body.size();
  do {
    std::uint8_t b = n & 0x7f;
    n >>= 7;
    if (n != 0) b |= 0x80;
    out.push_back(static_cast<char>(b));
  } while (n != 0);
  return out + body;
}

JournalContents parse_journal(std::string_view bytes) {
  JournalContents c;
  std::size_t pos = 0;
  while (pos < bytes.size()) {
    std::uint64_t len = 0;
    int shift = 0;
    std::size_t p = pos;
    bool have_len = false;
    while (p < bytes.size() && shift < 64) {
      const auto b = static_cast<std::uint8_t>(bytes[p++]);
      len |= static_cast<std::uint64_t>(b & 0x7f) << shift;
      shift += 7;
      if ((b & 0x80) == 0) {
        have_len = true;
        break;
      }
    }
    if (!have_len || len > bytes.size() - p) break;
    journal::JobRecord rec;
    if (!rec.ParseFromArray(bytes.data() + p, static_cast<int>(len))) break;
    c.records.push_back(from_proto(rec));
    pos = p + static_cast<std::size_t>(len);
    c.valid_bytes = pos;
  }
  c.torn_tail = c.valid_bytes < bytes.size();
  return c;
}

JournalContents read_journal(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    if (errno == ENOENT) return {};
    throw io_error("cannot open journal", path);
  }
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) throw io_error("cannot read journal", path);
  return parse_journal(s.str());
}

JournalWriter::JournalWriter(const std::string& path) : path_(path) {
  existing_ = read_journal(path);
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd_ < 0) throw io_error("cannot open journal", path);
  if (existing_.torn_tail) {
    if (::ftruncate(fd_, static_cast<off_t>(existing_.valid_bytes)) != 0 || ::fsync(fd_) != 0) {
      const auto e = io_error("cannot truncate the torn tail of journal", path);
      ::close(fd_);
      throw e;
    }
  }
}

JournalWriter::~JournalWriter() {
  if (fd_ >= 0) ::close(fd_);
}

void JournalWriter::append(const JournalRecord& r) {
  const std::string bytes = encode_journal_record(r);
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd_, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw io_error("cannot append to journal", path_);
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd_) != 0) throw io_error("cannot fsync journal", path_);
}

}  // namespace sintonia::tuner
