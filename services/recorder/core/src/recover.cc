#include "sintonia/recorder/recover.h"

#include <map>

namespace sintonia::recorder::mcap {
namespace {

// First pass only needs the compression and the extent; the second pass writes.
class NullVisitor : public RecordVisitor {};

class CopyVisitor : public RecordVisitor {
 public:
  CopyVisitor(McapWriter& w, RecoverReport& r) : w_(w), r_(r) {}
  void on_schema(const Schema& s) override {
    if (schemas_.insert(s.id).second) {
      w_.add_schema(s.name, s.encoding, s.data, s.id);
      ++r_.schemas;
    }
  }
  void on_channel(const Channel& c) override {
    if (channels_.insert(c.id).second) {
      w_.add_channel(c.topic, c.schema_id, c.message_encoding, c.metadata, c.id);
      ++r_.channels;
    }
  }
  void on_message(const MessageView& m) override {
    if (channels_.count(m.channel_id) == 0) return;  // a message without its channel is unusable
    w_.write_message(m.channel_id, m.sequence, m.log_time_ns, m.publish_time_ns, m.data);
    ++r_.messages;
  }
  void on_metadata(const Metadata& m) override {
    w_.add_metadata(m.name, m.metadata);
    ++r_.metadata;
  }

 private:
  McapWriter& w_;
  RecoverReport& r_;
  std::set<std::uint16_t> schemas_;
  std::set<std::uint16_t> channels_;
};

}  // namespace

RecoverReport recover_mcap(ByteView in, ByteSink& out, std::optional<Compression> compression,
                           WriterOptions options) {
  RecoverReport rep;
  NullVisitor nv;
  const ScanReport first = scan_mcap(in, nv);
  rep.source_complete = first.complete;
  rep.source_problem = first.problem;
  rep.source_bytes = in.size();
  rep.kept_bytes = first.complete ? in.size() : first.valid_end;
  rep.dropped_bytes = rep.source_bytes - rep.kept_bytes;
  rep.chunks_in = first.chunk_count;

  if (compression) {
    options.compression = *compression;
  } else if (!first.compressions.empty()) {
    options.compression = parse_compression(*first.compressions.begin());
  }
  if (!first.header.profile.empty()) options.profile = first.header.profile;

  McapWriter w(out, options);
  CopyVisitor cv(w, rep);
  // Only the intact prefix is replayed: records after a corrupt one are not trusted.
  scan_mcap(in.subspan(0, first.complete ? in.size() : first.valid_end), cv);
  w.add_metadata("sintonia.recovery",
                 {{"source_bytes", std::to_string(rep.source_bytes)},
                  {"kept_bytes", std::to_string(rep.kept_bytes)},
                  {"dropped_bytes", std::to_string(rep.dropped_bytes)},
                  {"source_complete", rep.source_complete ? "true" : "false"},
                  {"reason", rep.source_problem.empty() ? "none" : rep.source_problem},
                  {"messages", std::to_string(rep.messages)}});
  rep.output = w.close();
  return rep;
}

}  // namespace sintonia::recorder::mcap
