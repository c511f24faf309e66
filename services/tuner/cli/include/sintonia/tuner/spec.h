#pragma once
// The design-spec file of `sintonia design` / `sintonia evaluate` (format: services/tuner/README.md).
//
// Lines "key = value" without sections, read by sintonia/config/config_file.h ('#' starts a
// comment; blank lines ignored; keys are case-sensitive; a key given twice is an error). Lists are
// whitespace- or comma-separated numbers. Every key must be known: a misspelt key is an error
// naming it (no silent defaults).
#include <cstddef>
#include <istream>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "sintonia/config/config_file.h"
#include "sintonia/control/controller.h"
#include "sintonia/vrft/design.h"

namespace sintonia::tuner {

/// The spec's keys. A bad value throws std::invalid_argument "<where>: spec: <key> <problem>"
/// (where: "pi.spec:5", "pi.spec" for a missing key, "--set" for a key set on the command line;
/// the problem in the reader's words, "must be an integer in [0, 61] (got 1e9)").
class Spec {
 public:
  /// Throws config::ConfigError "<source>:<line>: ..." on a malformed line or a repeated key.
  static Spec parse(std::istream& in, const std::string& source);
  /// Sets or overrides a key (command-line --set key=value).
  void set(const std::string& key, const std::string& value);
  bool has(const std::string& key) const { return kv_.has(key); }
  std::string get(const std::string& key, const std::string& def) const;
  /// Throws std::invalid_argument naming the key if it is missing.
  std::string require(const std::string& key) const;
  /// Throws std::invalid_argument naming the key if the value is not a finite number.
  double get_double(const std::string& key, double def) const;
  double require_double(const std::string& key) const;
  /// Throws std::invalid_argument naming the key unless the value is an integer in [lo, hi].
  int get_int(const std::string& key, int def, int lo = std::numeric_limits<int>::min(),
              int hi = std::numeric_limits<int>::max()) const;
  bool get_bool(const std::string& key, bool def) const;
  /// Throws std::invalid_argument "<where>: spec: <key>: <n> values, at most <max_size>" for a
  /// longer list, "... must list at least one number" for an empty one.
  std::vector<double> get_list(const std::string& key, std::size_t max_size) const;
  /// Throws config::ConfigError "<where>: <key>: unknown key" for the first key never read
  /// (unknown/misspelt keys).
  void check_all_used() const { kv_.reject_unused(); }

 private:
  explicit Spec(config::Section kv) : kv_(std::move(kv)) {}
  config::Section kv_;  // the file's one section
};

/// Everything `design` needs, resolved from a Spec: the design itself and what the CLI reads and
/// prints around it.
struct DesignSetup {
  vrft::DesignSpec design;      // design.td is the flexible method's unit-gain shape
  std::string controller_kind;  // p | pi | pid | resonant | lpv_pid | lpv | feedback_gain
  std::vector<std::string> param_names;
  std::string td_description;
  std::string col_u = "u", col_y = "y", col_p = "p", col_r = "r", col_i_l = "i_l";
  // LTI controller instance with the class's structure (gains set after the design).
  int resonant_poles = 2;
  double resonant_f0_hz = 60.0, resonant_fs_hz = 21600.0;
};

/// Throws std::invalid_argument naming the key on any bad or missing value, and on a value beyond
/// the bounds of sintonia/vrft/limits.h (services/tuner/README.md, "Bounds"): coefficient lists,
/// so.delay, the models' time constants in samples, controller parameters, prefilter.ar_order,
/// options.skip_initial_rows. The designers' errors name the spec's keys ("spec: so.ts_s ...").
DesignSetup make_setup(const Spec& spec);

/// A controller of the setup's class with the given gains (LTI classes and LPV).
/// Throws std::invalid_argument naming "gains" on a size mismatch.
std::unique_ptr<control::Controller> make_controller(const DesignSetup& s, const std::vector<double>& gains,
                                                     const control::ScheduleRange& range = {});

}  // namespace sintonia::tuner
