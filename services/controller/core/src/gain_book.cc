#include "sintonia/controller/gain_book.h"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "sintonia/controller/structure_check.h"

namespace sintonia::controller {
namespace {

GainStatus error(GainError code, std::string message) { return {code, std::move(message)}; }

}  // namespace

std::string_view gain_error_name(GainError e) {
  switch (e) {
    case GainError::kOk: return "ok";
    case GainError::kWrongLoopId: return "wrong_loop_id";
    case GainError::kWrongLength: return "wrong_length";
    case GainError::kNotFinite: return "not_finite";
    case GainError::kOutOfBounds: return "out_of_bounds";
    case GainError::kStaleVersion: return "stale_version";
    case GainError::kUnstable: return "unstable";
    case GainError::kResonantOffF0: return "resonant_off_f0";
    case GainError::kBadZero: return "bad_zero";
    case GainError::kWrongNames: return "wrong_names";
    case GainError::kWrongStructure: return "wrong_structure";
    case GainError::kNothingStaged: return "nothing_staged";
    case GainError::kStagedMismatch: return "staged_mismatch";
    case GainError::kUnknownVersion: return "unknown_version";
    case GainError::kCorrupt: return "corrupt";
  }
  return "unknown";
}

GainStatus check_values(const LoopSpec& spec, const std::vector<double>& values) {
  std::ostringstream os;
  if (values.size() != spec.gain_names.size()) {
    os << "values must hold " << spec.gain_names.size() << " gains for loop '" << spec.loop_id
       << "' (got " << values.size() << ")";
    return error(GainError::kWrongLength, os.str());
  }
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      os << "values[" << i << "] (" << spec.gain_names[i] << ") must be finite (got " << values[i] << ")";
      return error(GainError::kNotFinite, os.str());
    }
  }
  for (std::size_t i = 0; i < values.size(); ++i) {
    const GainBound& b = spec.bounds[i];
    if (values[i] < b.min || values[i] > b.max) {
      os << "values[" << i << "] (" << spec.gain_names[i] << ") must be in [" << b.min << ", " << b.max
         << "] (got " << values[i] << ")";
      return error(GainError::kOutOfBounds, os.str());
    }
  }
  return check_structure(spec, values);
}

GainBook::GainBook(LoopSpec spec, std::vector<double> initial_values) : spec_(std::move(spec)) {
  validate_loop_spec(spec_);
  const GainStatus s = check_values(spec_, initial_values);
  if (!s.ok()) throw std::invalid_argument("initial " + s.message);
  active_ = make_set(std::move(initial_values), 1, 0);
  history_.push_back(active_);
}

std::shared_ptr<const GainVersion> GainBook::make_set(std::vector<double> values, std::uint64_t version,
                                                  std::uint64_t rollback_of, const std::string& by) const {
  auto set = std::make_shared<GainVersion>();
  set->loop_id = spec_.loop_id;
  set->controller_class = spec_.controller_class;
  set->names = spec_.gain_names;
  set->values = std::move(values);
  set->version = version;
  set->rollback_of = rollback_of;
  set->committed_by = by;
  set->hash = gain_set_hash(*set);
  return set;
}

GainStatus GainBook::validate(const Candidate& r) const {
  // Identity first: a candidate for another loop must not even be value-checked against ours.
  if (r.loop_id != spec_.loop_id) {
    return error(GainError::kWrongLoopId,
                 "loop_id must be '" + spec_.loop_id + "' (got '" + r.loop_id + "')");
  }
  if (r.expected_version != active_->version) {
    std::ostringstream os;
    os << "expected_version must be the active version " << active_->version << " of loop '"
       << spec_.loop_id << "' (got " << r.expected_version << ")";
    return error(GainError::kStaleVersion, os.str());
  }
  if (r.controller_class && *r.controller_class != spec_.controller_class) {
    return error(GainError::kWrongStructure, "structure must be " + std::string(controller_class_name(spec_.controller_class)) +
                                                 " for loop '" + spec_.loop_id + "' (got " +
                                                 std::string(controller_class_name(*r.controller_class)) + ")");
  }
  if (!r.names.empty() && r.names != spec_.gain_names) {
    std::string want, got;
    for (const auto& n : spec_.gain_names) want += (want.empty() ? "" : ",") + n;
    for (const auto& n : r.names) got += (got.empty() ? "" : ",") + n;
    return error(GainError::kWrongNames, "names must be [" + want + "] in this order (got [" + got + "])");
  }
  return check_values(spec_, r.values);
}

GainStatus GainBook::stage(const Candidate& candidate) {
  GainStatus s = validate(candidate);
  if (!s.ok()) return s;
  GainVersion staged;
  staged.loop_id = spec_.loop_id;
  staged.controller_class = spec_.controller_class;
  staged.names = spec_.gain_names;
  staged.values = candidate.values;
  staged_ = std::move(staged);
  staged_base_ = candidate.expected_version;
  return s;
}

void GainBook::discard_staged() noexcept {
  staged_.reset();
  staged_base_ = 0;
}

std::optional<StagedIdentity> GainBook::staged_identity() const {
  if (!staged_) return std::nullopt;
  const std::uint64_t v = last_version() + 1;
  return StagedIdentity{v, gain_set_hash(spec_.loop_id, spec_.controller_class, v, staged_->values)};
}

GainStatus GainBook::commit(std::optional<StagedIdentity> named, const std::string& by) {
  if (!staged_) {
    return error(GainError::kNothingStaged, "commit needs a staged set for loop '" + spec_.loop_id + "'");
  }
  if (named && *named != *staged_identity()) {
    const StagedIdentity held = *staged_identity();
    std::ostringstream os;
    os << "commit names staged set version " << named->version << " hash " << std::hex << named->hash
       << " but loop '" << spec_.loop_id << "' holds staged set version " << std::dec << held.version << " hash "
       << std::hex << held.hash << " (staged again since?)";
    return error(GainError::kStagedMismatch, os.str());
  }
  if (staged_base_ != active_->version) {
    std::ostringstream os;
    os << "staged set is based on version " << staged_base_ << " but the active version of loop '"
       << spec_.loop_id << "' is " << active_->version;
    return error(GainError::kStaleVersion, os.str());
  }
  auto set = make_set(staged_->values, last_version() + 1, 0, by);
  history_.push_back(set);
  active_ = std::move(set);
  discard_staged();
  return {};
}

GainStatus GainBook::rollback(std::uint64_t target_version, std::uint64_t expected_version, const std::string& by) {
  if (expected_version != active_->version) {
    std::ostringstream os;
    os << "expected_version must be the active version " << active_->version << " of loop '"
       << spec_.loop_id << "' (got " << expected_version << ")";
    return error(GainError::kStaleVersion, os.str());
  }
  auto target = find(target_version);
  if (!target) {
    std::ostringstream os;
    os << "target_version must be a committed version of loop '" << spec_.loop_id << "' in [1, "
       << last_version() << "] (got " << target_version << ")";
    return error(GainError::kUnknownVersion, os.str());
  }
  auto set = make_set(target->values, last_version() + 1, target_version, by);
  history_.push_back(set);
  active_ = std::move(set);
  return {};
}

GainStatus GainBook::restore(const std::vector<GainVersion>& history, std::uint64_t active_version) {
  if (history.empty()) return error(GainError::kCorrupt, "history must hold at least one committed set (got 0)");
  std::vector<std::shared_ptr<const GainVersion>> restored;
  std::shared_ptr<const GainVersion> active;
  std::uint64_t previous = 0;
  for (std::size_t i = 0; i < history.size(); ++i) {
    const GainVersion& h = history[i];
    std::ostringstream os;
    os << "history[" << i << "] (version " << h.version << "): ";
    if (h.loop_id != spec_.loop_id) {
      return error(GainError::kWrongLoopId, os.str() + "loop_id must be '" + spec_.loop_id + "' (got '" + h.loop_id + "')");
    }
    if (h.controller_class != spec_.controller_class) {
      return error(GainError::kCorrupt, os.str() + "structure must be " + std::string(controller_class_name(spec_.controller_class)) +
                                            " (got " + std::string(controller_class_name(h.controller_class)) + ")");
    }
    if (h.version <= previous) {
      os << "versions must increase strictly (previous " << previous << ")";
      return error(GainError::kCorrupt, os.str());
    }
    if (h.names != spec_.gain_names) {
      return error(GainError::kCorrupt, os.str() + "gain names differ from the loop's declaration");
    }
    GainStatus s = check_values(spec_, h.values);
    if (!s.ok()) return error(s.code, os.str() + s.message);
    if (gain_set_hash(h) != h.hash) {
      os << "hash mismatch (stored " << std::hex << h.hash << ", computed " << gain_set_hash(h) << ")";
      return error(GainError::kCorrupt, os.str());
    }
    if (h.rollback_of >= h.version) {
      os << "rollback_of must name an earlier version (got " << h.rollback_of << ")";
      return error(GainError::kCorrupt, os.str());
    }
    previous = h.version;
    auto set = std::make_shared<const GainVersion>(h);
    if (h.version == active_version) active = set;
    restored.push_back(std::move(set));
  }
  if (!active) {
    std::ostringstream os;
    os << "active_version " << active_version << " is not in the restored history";
    return error(GainError::kUnknownVersion, os.str());
  }
  history_ = std::move(restored);
  active_ = std::move(active);
  discard_staged();
  return {};
}

std::shared_ptr<const GainVersion> GainBook::find(std::uint64_t version) const noexcept {
  for (const auto& h : history_) {
    if (h->version == version) return h;
  }
  return nullptr;
}

}  // namespace sintonia::controller
