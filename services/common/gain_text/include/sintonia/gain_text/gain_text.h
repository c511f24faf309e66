#pragma once
// How the tools name and print the gains of a gain set, defined once.
#include <cstddef>
#include <string>

#include "sintonia/wire/types.h"

namespace sintonia::gain_text {

// The name of gain `i`: names[i], else "g<i>" (a set published without names).
std::string gain_name(const wire::GainSet& g, std::size_t i);
// "kp=0.1 ki=0.02": every gain as name=value, values read back exactly (text::num).
std::string gains_text(const wire::GainSet& g);

}  // namespace sintonia::gain_text
