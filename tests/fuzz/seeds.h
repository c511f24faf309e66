// Valid inputs for the binary formats' harnesses, built by the project's own writers: small MCAP
// recordings (each compression), a job journal and a gain-store file. fuzz_seeds writes them into
// a corpus directory; fuzz_requests reads datasets out of one recording.
#pragma once

#include <string>

#include "sintonia/recorder/compression.h"

namespace sintonia::fuzz {

// A closed recording of loop quad/rate: 40 samples with a gap, an experiment with its start and
// end markers, and a gain commit. Experiment id "e1".
std::string small_recording(recorder::mcap::Compression compression);
// The journal of a guarded-trial job on one loop, from accepted to done, and one left in its
// experiment.
std::string small_journal();
// The gain-store file of a PI loop with three committed versions and an answered request.
std::string small_gain_store();

}  // namespace sintonia::fuzz
