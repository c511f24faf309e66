#include "test_streams.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace sintonia::recorder::testing {

StreamGenerator::StreamGenerator(std::string asset, std::string loop, std::uint64_t seed,
                                 std::size_t batch_size, double ts_s, std::int64_t t0_ns)
    : asset_(std::move(asset)), loop_(std::move(loop)), seed_(seed), batch_size_(batch_size),
      ts_s_(ts_s), t0_ns_(t0_ns) {}

std::int64_t StreamGenerator::stamp_ns(std::uint64_t seq) const {
  return t0_ns_ + std::llround(static_cast<double>(seq) * ts_s_ * 1e9);
}

wire::SampleBatch StreamGenerator::batch(std::uint64_t index) const {
  std::mt19937_64 rng(seed_ * 1'000'003ULL + index);
  std::uniform_real_distribution<double> u(-10.0, 10.0);
  wire::SampleBatch b;
  b.asset_id = asset_;
  b.loop_id = loop_;
  b.first_seq = index * batch_size_;
  b.first_step = 1000 + static_cast<std::int64_t>(b.first_seq);
  b.first_stamp_ns = stamp_ns(b.first_seq);
  b.ts_s = ts_s_;
  b.gain_version = 1 + index / 50;
  b.experiment_id = (index / 20) % 2 == 1 ? "exp-" + std::to_string(index / 20) : "";
  b.switched_off = index % 7 == 3;
  for (std::size_t i = 0; i < batch_size_; ++i) {
    b.reference.push_back(u(rng));
    b.measurement.push_back(u(rng));
    b.control.push_back(u(rng));
    b.schedule.push_back(u(rng));
  }
  return b;
}

std::vector<SampleRow> StreamGenerator::rows(std::uint64_t index) const {
  const wire::SampleBatch b = batch(index);
  std::vector<SampleRow> out;
  for (std::size_t i = 0; i < batch_size_; ++i) {
    const std::uint64_t seq = b.first_seq + i;
    // Stamps as the recorder derives them from the batch: first stamp + round(i * ts).
    out.push_back(SampleRow{seq, b.first_step + static_cast<std::int64_t>(i),
                            b.first_stamp_ns + std::llround(static_cast<double>(i) * b.ts_s * 1e9),
                            b.ts_s, b.gain_version, b.experiment_id, b.reference[i], b.measurement[i],
                            b.control[i], b.schedule[i], b.switched_off});
  }
  return out;
}

namespace {
bool under(const std::string& path, const std::set<std::string>& prefixes) {
  for (const auto& p : prefixes) {
    if (path.rfind(p, 0) == 0) return true;
  }
  return false;
}

class SharedSink : public ByteSink {
 public:
  explicit SharedSink(std::shared_ptr<MemorySink> s) : s_(std::move(s)) {}
  IoStatus write(mcap::ByteView d) override { return s_->write(d); }
  IoStatus sync() override { return s_->sync(); }
  IoStatus close() override { return s_->close(); }
  std::string name() const override { return s_->name(); }

 private:
  std::shared_ptr<MemorySink> s_;
};
}  // namespace

IoStatus MemoryFileSystem::remove(const std::string& path) {
  if (files.erase(path) == 0) return IoStatus::Fail("unlink " + path + ": No such file or directory");
  return IoStatus::Ok();
}

IoStatus MemoryFileSystem::rename(const std::string& from, const std::string& to) {
  auto it = files.find(from);
  if (it == files.end()) return IoStatus::Fail("rename " + from + " to " + to + ": No such file or directory");
  MemorySink* s = it->second;
  files.erase(it);
  if (files.erase(to) != 0) order.erase(std::remove(order.begin(), order.end(), to), order.end());
  files[to] = s;
  std::replace(order.begin(), order.end(), from, to);
  return IoStatus::Ok();
}

IoStatus MemoryFileSystem::list(const std::string& dir, std::vector<std::string>& names) {
  names.clear();
  const std::string prefix = dir + "/";
  for (const auto& [path, sink] : files) {
    if (path.rfind(prefix, 0) == 0 && path.find('/', prefix.size()) == std::string::npos) {
      names.push_back(path.substr(prefix.size()));
    }
  }
  return IoStatus::Ok();
}

IoStatus MemoryFileSystem::read(const std::string& path, mcap::Bytes& out) {
  auto it = files.find(path);
  if (it == files.end()) return IoStatus::Fail("open " + path + ": No such file or directory");
  out = it->second->bytes();
  return IoStatus::Ok();
}

void MemoryFileSystem::put(const std::string& path, const mcap::Bytes& bytes) {
  IoStatus st;
  auto sink = create(path, st);
  sink->write(bytes);
  sink->close();
}

IoStatus MemoryFileSystem::make_directories(const std::string& path) {
  if (under(path, unwritable)) return IoStatus::Fail("mkdir " + path + ": Permission denied");
  return IoStatus::Ok();
}

std::unique_ptr<ByteSink> MemoryFileSystem::create(const std::string& path, IoStatus& status) {
  if (under(path, unwritable)) {
    status = IoStatus::Fail("create " + path + ": Permission denied");
    return nullptr;
  }
  if (files.count(path) != 0) {
    status = IoStatus::Fail("create " + path + ": File exists");
    return nullptr;
  }
  std::uint64_t cap = 0;
  for (const auto& [prefix, c] : capacity) {
    if (path.rfind(prefix, 0) == 0) cap = c;
  }
  auto s = std::make_shared<MemorySink>(path, cap);
  storage.push_back(s);
  files[path] = s.get();
  order.push_back(path);
  status = IoStatus::Ok();
  return std::make_unique<SharedSink>(s);
}

}  // namespace sintonia::recorder::testing
