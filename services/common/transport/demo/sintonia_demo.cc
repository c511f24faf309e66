// The smallest live Sintonia: two processes exchanging typed samples over DDS on loopback.
//   sintonia-demo talker   <transport flags> [--samples N]  publishes N LoopSamples of a 1 Hz sine
//                                                          at 100 Hz, and its Heartbeat (state)
//   sintonia-demo listener <transport flags> [--samples N]  prints the talker's heartbeat and every
//                                                          10th sample, checks sequence numbers; exit 0
//                                                          when all N arrived in order
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>
#include <thread>

#include "sintonia/transport/flags.h"
#include "sintonia/transport/topics.h"

namespace st = sintonia::transport;
namespace sw = sintonia::wire;
using namespace std::chrono_literals;

namespace {

constexpr double kTs = 0.01;

int talker(st::Transport& t, int samples) {
  st::Writer<sw::Heartbeat> hb(t, st::topics::heartbeats());
  st::Writer<sw::LoopSample> w(t, st::topic<sw::LoopSample>("sintonia/demo/samples", st::QosClass::kStreamReliable));
  sw::Heartbeat beat;
  beat.service_id = "demo-talker";
  beat.service_kind = "demo";
  beat.vendor = std::string(st::to_string(t.backend()));
  hb.write(beat);
  if (!w.wait_for_readers(1, 20s)) {
    std::cerr << "talker: no listener matched within 20 s\n";
    return 1;
  }
  std::this_thread::sleep_for(1s);  // cross-vendor matching settles after the first match
  for (int k = 0; k < samples; ++k) {
    sw::LoopSample s;
    s.asset_id = "demo-quad";
    s.loop_id = "rate";
    s.seq = static_cast<std::uint64_t>(k);
    s.step = k;
    s.reference = std::sin(2 * M_PI * k * kTs);
    s.measurement = 0.9 * s.reference;
    w.write(s);
    std::this_thread::sleep_for(std::chrono::duration<double>(kTs));
  }
  std::this_thread::sleep_for(500ms);
  std::cout << "talker (" << beat.vendor << "): sent " << samples << " samples" << std::endl;
  return 0;
}

int listener(st::Transport& t, int samples) {
  st::Reader<sw::Heartbeat> hb(t, st::topics::heartbeats());
  st::Reader<sw::LoopSample> r(t, st::topic<sw::LoopSample>("sintonia/demo/samples", st::QosClass::kStreamReliable));
  if (auto beat = hb.take(20s)) {
    std::cout << "listener (" << st::to_string(t.backend()) << "): talker " << beat->service_id << " runs on "
              << beat->vendor << std::endl;
  }
  std::uint64_t next = 0;
  int lost = 0;
  while (static_cast<int>(next) < samples) {
    auto s = r.take(5s);
    if (!s) break;
    if (s->seq != next) lost += static_cast<int>(s->seq - next);
    next = s->seq + 1;
    if (s->seq % 10 == 0) std::printf("  k=%3lld  r=%+.3f  y=%+.3f\n", static_cast<long long>(s->step), s->reference, s->measurement);
  }
  std::cout << "listener: received " << next - static_cast<std::uint64_t>(lost) << " of " << samples << " samples, "
            << lost << " lost" << std::endl;
  return static_cast<int>(next) == samples && lost == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  try {
    st::Config config = st::parse_transport_flags(args);
    int samples = 200;
    if (args.size() == 3 && args[1] == "--samples") samples = std::stoi(args[2]);
    if (args.empty() || (args[0] != "talker" && args[0] != "listener") || (args.size() != 1 && args.size() != 3)) {
      std::cerr << "usage: sintonia-demo talker|listener [--samples N]\n" << st::transport_flags_help();
      return 2;
    }
    config.participant_name = "demo-" + args[0];
    auto t = st::make_transport(config);
    return args[0] == "talker" ? talker(*t, samples) : listener(*t, samples);
  } catch (const st::TransportError& e) {
    std::cerr << "sintonia-demo: " << e.what() << "\n";
    return 2;
  }
}
