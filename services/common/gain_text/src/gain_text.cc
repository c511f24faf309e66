#include "sintonia/gain_text/gain_text.h"

#include "sintonia/text/text.h"

namespace sintonia::gain_text {

std::string gain_name(const wire::GainSet& g, std::size_t i) {
  return i < g.names.size() ? g.names[i] : "g" + std::to_string(i);
}

std::string gains_text(const wire::GainSet& g) {
  std::string out;
  for (std::size_t i = 0; i < g.values.size(); ++i) out += (i ? " " : "") + gain_name(g, i) + "=" + text::num(g.values[i]);
  return out;
}

}  // namespace sintonia::gain_text
