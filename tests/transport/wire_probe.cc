// Test helper process: writes or verifies every wire type over a real DDS backend.
//   wire_probe write  <transport flags>   publishes every type in every variant on its own
//                                         transient-local topic, prints "WRITTEN <n>", waits for SIGTERM
//   wire_probe read   <transport flags>   joins late, checks every field of every sample, prints one line
//                                         per topic and "VERIFIED <ok>/<expected>"; exit 0 when all match
//   wire_probe state-write / state-read   keyed state: several versions per key are written; the late
//                                         reader must see exactly the last version of each key
#include <signal.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "sintonia/transport/flags.h"
#include "samples.h"
#include "sintonia/transport/typed.h"

namespace st = sintonia::transport;
namespace sw = sintonia::wire;
using sintonia::testing::first_difference;
using sintonia::testing::kVariants;
using sintonia::testing::make_sample;
using sintonia::testing::variant_name;

namespace {

std::atomic<bool> g_stop{false};

void wait_for_stop(std::chrono::seconds limit) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  while (!g_stop && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

template <class T>
std::string probe_topic(sintonia::testing::Variant v) {
  std::string name(sw::TypeInfo<T>::kName);
  return "probe/" + name.substr(name.rfind(':') + 1) + "/" + variant_name(v);
}

int write_all(st::Transport& transport) {
  std::vector<std::shared_ptr<void>> writers;
  int count = 0, salt = 0;
  sw::for_each_type([&]<class T>() {
    ++salt;
    for (auto v : kVariants) {
      auto w = std::make_shared<st::Writer<T>>(transport, st::topic<T>(probe_topic<T>(v), st::QosClass::kState));
      if (!w->write(make_sample<T>(v, salt))) {
        std::cerr << "write failed on " << probe_topic<T>(v) << "\n";
        return;
      }
      writers.push_back(w);
      ++count;
    }
  });
  std::cout << "WRITTEN " << count << std::endl;
  wait_for_stop(std::chrono::seconds(120));
  return 0;
}

int read_all(st::Transport& transport) {
  std::mutex mutex;
  std::map<std::string, std::string> results;  // topic -> "OK" or the problem
  std::vector<std::shared_ptr<void>> readers;
  int expected = 0, salt = 0;
  sw::for_each_type([&]<class T>() {
    ++salt;
    for (auto v : kVariants) {
      const std::string name = probe_topic<T>(v);
      auto want = std::make_shared<T>(make_sample<T>(v, salt));
      ++expected;
      readers.push_back(std::make_shared<st::Subscription<T>>(
          transport, st::topic<T>(name, st::QosClass::kState), [&, name, want](const T& got) {
            std::lock_guard lock(mutex);
            auto [it, first] = results.try_emplace(name, "OK");
            if (auto d = first_difference(*want, got)) it->second = "MISMATCH " + *d;
            else if (!first && it->second == "OK") it->second = "DUPLICATE sample";
          }));
    }
  });
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < deadline) {
    {
      std::lock_guard lock(mutex);
      if (static_cast<int>(results.size()) == expected) break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // let duplicates show up
  readers.clear();
  int ok = 0;
  for (auto& [name, result] : results) {
    std::cout << result.substr(0, 2000) << " " << name << "\n";
    ok += result == "OK";
  }
  std::cout << "VERIFIED " << ok << "/" << expected << std::endl;
  return ok == expected ? 0 : 1;
}

sw::GainState gain_state(const std::string& asset, std::uint64_t version) {
  sw::GainState s;
  s.asset_id = asset;
  s.loop_id = "rate";
  s.active.asset_id = asset;
  s.active.loop_id = "rate";
  s.active.controller_class = sw::ControllerClass::CTRL_P;
  s.active.version = version;
  s.active.names = {"kp"};
  s.active.values = {0.01 * static_cast<double>(version)};
  for (std::uint64_t v = 1; v <= version; ++v) s.history.push_back(v);
  return s;
}

// Versions written per key; the last is the live one.
const std::map<std::string, std::uint64_t> kStateVersions{{"quad-1", 5}, {"quad-2", 2}, {"ups-1", 1}};

int state_write(st::Transport& transport) {
  st::Writer<sw::GainState> w(transport, st::topic<sw::GainState>("probe/gain_state", st::QosClass::kState));
  for (auto& [asset, last] : kStateVersions) {
    for (std::uint64_t v = 1; v <= last; ++v) {
      if (!w.write(gain_state(asset, v))) return 1;
    }
  }
  std::cout << "WRITTEN " << kStateVersions.size() << std::endl;
  wait_for_stop(std::chrono::seconds(120));
  return 0;
}

int state_read(st::Transport& transport) {
  std::mutex mutex;
  std::vector<sw::GainState> got;
  st::Subscription<sw::GainState> sub(transport, st::topic<sw::GainState>("probe/gain_state", st::QosClass::kState),
                                      [&](const sw::GainState& s) {
                                        std::lock_guard lock(mutex);
                                        got.push_back(s);
                                      });
  st::wait_until([&] { std::lock_guard lock(mutex); return got.size() >= kStateVersions.size(); },
                 std::chrono::seconds(30));
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // older versions would arrive by now
  std::lock_guard lock(mutex);
  int bad = 0;
  for (auto& s : got) {
    auto it = kStateVersions.find(s.asset_id);
    const bool live = it != kStateVersions.end() && s.active.version == it->second && s == gain_state(s.asset_id, it->second);
    std::cout << (live ? "LIVE " : "STALE ") << s.asset_id << " v" << s.active.version << "\n";
    bad += live ? 0 : 1;
  }
  std::cout << "RECEIVED " << got.size() << " OF " << kStateVersions.size() << std::endl;
  return bad == 0 && got.size() == kStateVersions.size() ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  signal(SIGTERM, [](int) { g_stop = true; });
  std::vector<std::string> args(argv + 1, argv + argc);
  try {
    st::Config config = st::parse_transport_flags(args);
    if (args.size() != 1) {
      std::cerr << "usage: wire_probe write|read|state-write|state-read [transport flags]\n";
      return 2;
    }
    auto transport = st::make_transport(config);
    const std::string& mode = args[0];
    if (mode == "write") return write_all(*transport);
    if (mode == "read") return read_all(*transport);
    if (mode == "state-write") return state_write(*transport);
    if (mode == "state-read") return state_read(*transport);
    std::cerr << "unknown mode " << mode << "\n";
    return 2;
  } catch (const st::TransportError& e) {
    std::cerr << "wire_probe: " << e.what() << "\n";
    return 3;
  }
}
