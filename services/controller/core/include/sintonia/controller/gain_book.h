#pragma once
// The gain book of one loop: active complete set, a staged set, and the history of committed
// versions. stage → validate → commit; rollback to any earlier version.
//
// Every operation either succeeds or returns a GainStatus with a specific code and a message
// naming the field, and then changes nothing (active, staged and history are untouched).

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "sintonia/controller/gain_set.h"
#include "sintonia/controller/loop_spec.h"

namespace sintonia::controller {

enum class GainError : std::uint8_t {
  kOk,
  kWrongLoopId,      // the request names another loop
  kWrongLength,      // the value vector's length differs from the declared gain count
  kNotFinite,        // a value is NaN or infinite
  kOutOfBounds,      // a value lies outside its declared bound
  kStaleVersion,     // expected_version is not the active version
  kUnstable,         // a controller pole outside the unit circle (other than the allowed ones)
  kResonantOffF0,    // the resonant pair is not on e^(±j2πf₀ts)
  kBadZero,          // require_stable_positive_zeros: a zero outside the unit circle or Re ≤ 0
  kWrongNames,       // the request names its gains differently from the declaration
  kWrongStructure,   // the request is for another controller structure
  kNothingStaged,    // commit without a staged set
  kStagedMismatch,   // the commit names another staged set (version, hash) than the one held
  kUnknownVersion,   // rollback to a version that was never committed
  kCorrupt           // restore: a set's hash, loop, structure or ordering is inconsistent
};
std::string_view gain_error_name(GainError e);

struct GainStatus {
  GainError code = GainError::kOk;
  std::string message;  // empty when ok
  bool ok() const noexcept { return code == GainError::kOk; }
};

// A candidate set to stage on one loop (what a stage request carries). It may change only its own
// loop (loop_id) and must be based on the active version (expected_version), so concurrent editors
// cannot overwrite each other silently.
struct Candidate {
  Candidate() = default;
  Candidate(std::string loop_id_in, std::uint64_t expected_version_in, std::vector<double> values_in,
            std::vector<std::string> names_in = {}, std::optional<ControllerClass> class_in = std::nullopt)
      : loop_id(std::move(loop_id_in)),
        expected_version(expected_version_in),
        values(std::move(values_in)),
        names(std::move(names_in)),
        controller_class(class_in) {}

  std::string loop_id;
  std::uint64_t expected_version = 0;
  std::vector<double> values;
  // Optional: when non-empty, must equal the declared gain names in order (so that a requester
  // with another ordering is refused instead of silently mis-assigning gains).
  std::vector<std::string> names;
  // Optional: when set, must equal the loop's controller class.
  std::optional<ControllerClass> controller_class;
};

// Checks a value vector against the declaration: length, finiteness, bounds, then the
// structure checks (see structure_check.h). Pure; returns the first failure.
GainStatus check_values(const LoopSpec& spec, const std::vector<double>& values);

// What a commit of the staged set would make active: its version and hash. A commit names it, so
// that it commits exactly the set its requester staged and no set staged since by anyone else.
struct StagedIdentity {
  std::uint64_t version = 0;  // last_version() + 1
  std::uint64_t hash = 0;     // gain_set_hash of the staged values at that version
  bool operator==(const StagedIdentity&) const = default;
};

class GainBook {
 public:
  // Validates spec (validate_loop_spec) and initial_values (check_values); throws
  // std::invalid_argument with the status message on failure. The initial set is committed as
  // version 1.
  GainBook(LoopSpec spec, std::vector<double> initial_values);

  // Dry run of stage(): no state change in any case.
  GainStatus validate(const Candidate& candidate) const;
  // Validates and holds the request as the staged set (replacing an earlier staged set).
  GainStatus stage(const Candidate& candidate);
  // Drops the staged set, if any.
  void discard_staged() noexcept;
  // Commits the staged set as version last_version() + 1, which becomes active; clears the
  // staged set. kNothingStaged without one; kStagedMismatch when `named` is given and is not the
  // staged set's identity; kStaleVersion when the active version moved since stage() (the staged
  // set is kept, so the caller sees why and may discard it).
  // `by` is recorded as the new version's committed_by.
  GainStatus commit(std::optional<StagedIdentity> named = std::nullopt, const std::string& by = "");
  // The staged set's identity, or nullopt without one.
  std::optional<StagedIdentity> staged_identity() const;
  // Makes the values of an earlier committed version active again, as a new version
  // last_version() + 1 with rollback_of = target_version (versions never go backwards, so
  // late joiners and the stale check stay consistent). expected_version as in Candidate.
  GainStatus rollback(std::uint64_t target_version, std::uint64_t expected_version, const std::string& by = "");

  // Replaces the whole book with a persisted history (oldest first, versions strictly
  // increasing) and its active version. Every set is checked (loop, structure, values, hash);
  // on any failure kCorrupt/other and nothing changes. Drops any staged set on success.
  GainStatus restore(const std::vector<GainVersion>& history, std::uint64_t active_version);

  const LoopSpec& spec() const noexcept { return spec_; }
  // The active set: immutable, shared so a loop core can keep using it after later commits.
  std::shared_ptr<const GainVersion> active() const noexcept { return active_; }
  const std::optional<GainVersion>& staged() const noexcept { return staged_; }
  std::uint64_t staged_base_version() const noexcept { return staged_base_; }
  const std::vector<std::shared_ptr<const GainVersion>>& history() const noexcept { return history_; }
  std::uint64_t last_version() const noexcept { return history_.back()->version; }
  // The committed set of a version, or nullptr.
  std::shared_ptr<const GainVersion> find(std::uint64_t version) const noexcept;

 private:
  std::shared_ptr<const GainVersion> make_set(std::vector<double> values, std::uint64_t version,
                                          std::uint64_t rollback_of, const std::string& by = "") const;

  LoopSpec spec_;
  std::shared_ptr<const GainVersion> active_;
  std::optional<GainVersion> staged_;
  std::uint64_t staged_base_ = 0;
  std::vector<std::shared_ptr<const GainVersion>> history_;
};

}  // namespace sintonia::controller
