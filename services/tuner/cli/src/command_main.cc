// sintonia-design and sintonia-evaluate (SINTONIA_TUNER_CMD names which), run by `sintonia X`.
#include <iostream>
#include <string>
#include <string_view>
#include <vector>

#include "sintonia/tuner/commands.h"

int main(int argc, char** argv) {
  using namespace sintonia::tuner;
  const std::vector<std::string> args(argv + 1, argv + argc);
  constexpr std::string_view cmd = SINTONIA_TUNER_CMD;
  return cmd == "design" ? cmd_design(args, std::cout, std::cerr) : cmd_evaluate(args, std::cout, std::cerr);
}
