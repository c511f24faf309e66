// fuzz_seeds DIR: writes the binary formats' seed inputs (seeds.h) into DIR/<harness>/, the
// corpus directories tests/fuzz/run.sh gives the harnesses beside the committed text seeds.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

#include "seeds.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: fuzz_seeds DIR\n";
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  auto put = [&](const std::string& harness, const std::string& name, const std::string& bytes) {
    std::filesystem::create_directories(dir / harness);
    std::ofstream(dir / harness / name, std::ios::binary) << bytes;
  };
  using sintonia::recorder::mcap::Compression;
  put("fuzz_mcap", "none.mcap", sintonia::fuzz::small_recording(Compression::kNone));
  put("fuzz_mcap", "zstd.mcap", sintonia::fuzz::small_recording(Compression::kZstd));
  put("fuzz_mcap", "lz4.mcap", sintonia::fuzz::small_recording(Compression::kLz4));
  put("fuzz_journal", "two_jobs.bin", sintonia::fuzz::small_journal());
  put("fuzz_gain_store", "velocity.gains", sintonia::fuzz::small_gain_store());
  return 0;
}
