// Every request type a rogue participant can send, with any field values (NaN, infinities, huge
// sizes, enum values outside their range as a CDR decoder would deliver them): tuning requests and
// job controls into the tuner's job engine, gain requests and experiment commands into a
// controller loop, dataset requests into the recorder's reading of a recording. Each is answered
// (accepted or refused); none may crash, hang or read out of bounds.
#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "seeds.h"
#include "sintonia/controller/controller_config.h"
#include "sintonia/controller/gain_book.h"
#include "sintonia/controller/loop_host.h"
#include "sintonia/fleet/fleet_file.h"
#include "sintonia/recorder/byte_sink.h"
#include "sintonia/recorder/dataset_export.h"
#include "sintonia/tuner/job_engine.h"

namespace {

namespace sc = sintonia::controller;
namespace tu = sintonia::tuner;
namespace wire = sintonia::wire;

constexpr const char* kFleet = R"(
[asset quad]
levels = rate
reference = constant
[loop quad rate]
structure = pi
ts_s = 0.0041
gains = kp ki
initial = 0.04 0.001
min = 0 -1
max = 1 1
u_min = -1
u_max = 1
experiment_max_amplitude = 0.5
experiment_max_duration_s = 20
allowed_requesters = op tuner
)";

// Field values from the fuzzer's bytes.
struct Gen {
  FuzzedDataProvider& in;
  std::string str() { return in.ConsumeRandomLengthString(48); }
  double num() {
    switch (in.ConsumeIntegralInRange<int>(0, 7)) {
      case 0: return std::numeric_limits<double>::quiet_NaN();
      case 1: return std::numeric_limits<double>::infinity();
      case 2: return -std::numeric_limits<double>::infinity();
      case 3: return std::numeric_limits<double>::max();
      case 4: return in.ConsumeIntegralInRange<int>(-3, 3);
      default: return in.ConsumeFloatingPoint<double>();
    }
  }
  template <class E>
  E en() {  // mostly in range, sometimes any 32-bit value
    const auto n = static_cast<std::int32_t>(wire::EnumInfo<E>::kNames.size());
    return static_cast<E>(in.ConsumeBool() ? in.ConsumeIntegralInRange<std::int32_t>(0, n - 1)
                                           : in.ConsumeIntegral<std::int32_t>());
  }
  std::size_t size() { return in.ConsumeBool() ? in.ConsumeIntegralInRange<std::size_t>(0, 4) : in.ConsumeIntegralInRange<std::size_t>(0, 600); }
  std::vector<double> nums() {
    std::vector<double> v(size());
    for (auto& x : v) x = num();
    return v;
  }
  std::vector<std::string> strs() {
    std::vector<std::string> v(in.ConsumeIntegralInRange<std::size_t>(0, 5));
    for (auto& s : v) s = str();
    return v;
  }
  std::string name(std::initializer_list<const char*> known) {  // a known name, or anything
    const auto i = in.ConsumeIntegralInRange<std::size_t>(0, known.size());
    return i < known.size() ? known.begin()[i] : str();
  }
  wire::RequestHeader header() { return {str(), name({"op", "tuner", "mallory"}), in.ConsumeIntegral<std::int64_t>()}; }
  wire::TransferFunction tf() { return {nums(), nums()}; }
  wire::ExperimentDesign design() {
    wire::ExperimentDesign d;
    d.excitation = en<wire::ExcitationKind>();
    d.amplitude = num();
    d.offset = num();
    d.duration_s = num();
    d.period_s = num();
    d.tones_hz = nums();
    d.seed = in.ConsumeIntegral<std::uint32_t>();
    d.output_limit = num();
    d.max_saturation_s = num();
    d.load_step_at_s = num();
    d.load_step_duration_s = num();
    d.load_step_admittance_s = num();
    d.settle_s = num();
    d.levels = nums();
    return d;
  }
};

struct World {
  sc::AssetConfig asset = sc::controller_assets_from(sintonia::fleet::parse_fleet_text(kFleet, "fuzz.conf")).at(0);
  std::string recording = sintonia::fuzz::small_recording(sintonia::recorder::mcap::Compression::kZstd);

  tu::LoopConfig tuner_loop() const {
    const sc::LevelConfig& l = asset.levels.at(0);
    tu::LoopConfig c;
    c.descriptor.asset_id = asset.asset_id;
    c.descriptor.loop_id = l.loop_id;
    c.descriptor.controller_class = l.hosted.spec.controller_class;
    c.descriptor.ts_s = l.hosted.spec.ts_s;
    c.descriptor.allowed_requesters = l.hosted.allowed_requesters;
    c.spec = l.hosted.spec;
    const sc::GainBook book(l.hosted.spec, l.hosted.initial_values);
    c.active.asset_id = asset.asset_id;
    c.active.loop_id = l.loop_id;
    c.active.controller_class = c.spec.controller_class;
    c.active.version = book.active()->version;
    c.active.hash = book.active()->hash;
    c.active.names = book.active()->names;
    c.active.values = book.active()->values;
    return c;
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const World world;
  FuzzedDataProvider in(data, size);
  Gen g{in};
  tu::JobEngine engine({world.tuner_loop()});
  sc::LoopHost host(world.asset.levels.at(0).hosted, nullptr);
  double now_s = 0.0;
  while (in.remaining_bytes() > 0) {
    now_s += 0.1;
    switch (in.ConsumeIntegralInRange<int>(0, 4)) {
      case 0: {
        wire::TuningRequest r;
        r.req = g.header();
        r.job_id = g.name({"j1", "j2"});
        r.asset_id = g.name({"quad"});
        r.loop_ids = in.ConsumeBool() ? std::vector<std::string>{"rate"} : g.strs();
        r.recipe = g.name({"generic", "lpv", "quad_cascade", "ups", "cstr"});
        r.method = g.en<wire::TuningMethod>();
        r.controller_class = g.en<wire::ControllerClass>();
        r.reference_model.kind = g.en<wire::ReferenceModelKind>();
        r.reference_model.model = g.tf();
        for (std::size_t i = in.ConsumeIntegralInRange<std::size_t>(0, 4); i > 0; --i)
          r.reference_model.params.push_back({g.name({"tau_s", "wn", "zeta", "delay"}), g.num()});
        r.filter = g.en<wire::FilterKind>();
        r.user_filter = g.tf();
        r.spectral_ar_order = in.ConsumeIntegral<std::int32_t>();
        r.experiment = g.design();
        r.policy = g.en<wire::ApplyPolicy>();
        r.experiment_timeout_s = g.num();
        r.job_timeout_s = g.num();
        r.trial = g.design();
        (void)engine.on_request(r, now_s);
        break;
      }
      case 1: {
        wire::JobControl c{g.header(), g.name({"j1", "j2"}), g.en<wire::JobAction>()};
        (void)engine.on_control(c, now_s);
        (void)engine.on_time(now_s);
        break;
      }
      case 2: {
        wire::GainRequest r;
        r.req = g.header();
        r.asset_id = g.name({"quad"});
        r.loop_id = g.name({"rate"});
        r.action = g.en<wire::GainAction>();
        r.gains = {r.asset_id, r.loop_id, g.en<wire::ControllerClass>(), in.ConsumeIntegral<std::uint64_t>(),
                   in.ConsumeIntegral<std::uint64_t>(), g.strs(), g.nums()};
        r.expected_version = in.ConsumeIntegralInRange<std::uint64_t>(0, 4);
        r.target_version = in.ConsumeIntegralInRange<std::uint64_t>(0, 4);
        r.job_id = g.name({"j1", ""});
        r.lease_s = g.num();
        (void)host.handle_gain(r, static_cast<std::int64_t>(now_s * 1e9));
        break;
      }
      case 3: {
        wire::ExperimentCommand c;
        c.req = g.header();
        c.asset_id = g.name({"quad"});
        c.loop_id = g.name({"rate"});
        c.experiment_id = g.str();
        c.action = g.en<wire::ExperimentAction>();
        c.design = g.design();
        c.job_id = g.name({"j1", ""});
        c.lease_s = g.num();
        (void)host.handle_experiment(c, static_cast<std::int64_t>(now_s * 1e9));
        break;
      }
      default: {
        sintonia::recorder::DatasetRequest r{g.name({"quad"}), g.name({"rate"}), g.name({"e1", ""}),
                                             in.ConsumeIntegral<std::int64_t>(), in.ConsumeIntegral<std::int64_t>()};
        const auto* b = reinterpret_cast<const std::uint8_t*>(world.recording.data());
        sintonia::recorder::MemorySink out("dataset", 16u << 20);
        (void)sintonia::recorder::answer_dataset_request({{b, world.recording.size()}}, r, out);
      }
    }
  }
  return 0;
}
