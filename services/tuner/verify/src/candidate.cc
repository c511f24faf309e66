#include "sintonia/tuner/candidate.h"

#include <exception>

#include "sintonia/controller/gain_book.h"

namespace sintonia::tuner {

CandidateCheck validate_candidate(const controller::LoopSpec& spec, const std::vector<double>& values) {
  CandidateCheck c;
  try {
    const controller::GainStatus s = controller::check_values(spec, values);
    c.ok = s.ok();
    c.code = std::string(controller::gain_error_name(s.code));
    c.message = s.message;
  } catch (const std::exception& e) {
    // The structure check builds the controller class, which throws on a declaration it cannot host.
    c.ok = false;
    c.code = "invalid";
    c.message = e.what();
  }
  return c;
}

}  // namespace sintonia::tuner
