// sintonia-gains: `sintonia gains` (run through the `sintonia` front end, or directly).
#include <iostream>

#include "sintonia/ops/ops_commands.h"

int main(int argc, char** argv) {
  return sintonia::ops::run_gains(std::vector<std::string>(argv + 1, argv + argc), std::cout, std::cerr);
}
