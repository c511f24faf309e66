// A pure registry of plant instances keyed by (asset_id, plant_id), built from configuration
// descriptions (a kind plus key/value doubles). The daemon owns one and the transport around it.
#pragma once

#include <compare>
#include <cstddef>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "sintonia/plantsim/plant.h"

namespace sintonia::plantsim {

using ParamMap = std::map<std::string, double, std::less<>>;

// Kinds (the names match the IDL's AssetKind):
//   "quadcopter" → QuadRollAxis, "ups" → UpsInverter, "lpv" → LpvPlant, "cstr" → Cstr.
// Parameters are the fields of each Params struct, by the same names, as doubles, plus:
//   quadcopter: noise_seed is an integer in [0, 2^53].
//   ups: noise_seed as above; the load is load_admittance_s (initial, S) and optionally
//        load_step_at_s (time of the step, rounded to the nearest sample), load_step_admittance_s
//        (default 0.2 S = 5 Ω) and load_restore_at_s (back to load_admittance_s; > load_step_at_s).
//   lpv: substeps and noise_seed are integers; any of p_profile_lo (default 0.4), p_profile_hi (1.6),
//        p_profile_period_s (90), p_profile_phase_rad (0) switches p to the profile mode.
//   cstr: substeps and noise_seed are integers.
// Missing parameters keep the Params defaults (the theses' values).
const std::vector<std::string>& plant_kinds();
// The accepted parameter names of a kind, sorted. Throws std::invalid_argument naming "kind" for
// an unknown kind.
const std::vector<std::string>& parameter_names(std::string_view kind);

// Builds one plant. Throws std::invalid_argument with a message naming the offending field:
//   "kind must be one of cstr, lpv, quadcopter, ups (got \"x\")",
//   "unknown parameter \"foo\" for kind quadcopter; allowed: ...",
//   "noise_seed must be an integer in [0, 9007199254740992] (got 1.5)",
//   or the plant's own validation message ("ts_s must be finite and > 0 (got -1)").
std::unique_ptr<Plant> make_plant(std::string_view kind, const ParamMap& params);

struct PlantKey {
  std::string asset_id;
  std::string plant_id;
  auto operator<=>(const PlantKey&) const = default;
};

struct PlantSpec {
  std::string asset_id;
  std::string plant_id;
  std::string kind;
  ParamMap params;
};

class PlantHost {
 public:
  // Builds and registers a plant. Throws std::invalid_argument, the host unchanged, if asset_id
  // or plant_id is empty ("asset_id must be non-empty"), if the key is taken ("plant
  // <asset>/<plant> already exists"), or if make_plant() throws; the message is prefixed with
  // "plant <asset>/<plant>: ".
  Plant& add(const PlantSpec& spec);
  // Registers an already-built plant (same key rules; throws naming "plant" if it is null).
  Plant& add(const PlantKey& key, std::unique_ptr<Plant> plant);
  // Builds every spec, or none: on the first failure nothing is added and the error is rethrown.
  void add_all(const std::vector<PlantSpec>& specs);

  // nullptr when absent.
  Plant* find(std::string_view asset_id, std::string_view plant_id);
  const Plant* find(std::string_view asset_id, std::string_view plant_id) const;
  // The kind given at add(spec) ("" for plants added already built).
  std::string kind_of(std::string_view asset_id, std::string_view plant_id) const;
  bool remove(std::string_view asset_id, std::string_view plant_id);
  std::size_t size() const { return plants_.size(); }
  std::vector<PlantKey> keys() const;  // sorted by (asset_id, plant_id)
  void reset_all();

 private:
  struct Entry {
    std::string kind;
    std::unique_ptr<Plant> plant;
  };
  static void check_key(const PlantKey& key);
  std::map<PlantKey, Entry> plants_;
};

}  // namespace sintonia::plantsim
