// Test binary for the kill -9 durability test (durability_test.cc). Not a product.
//
//   durability_probe <dir> run <n>   restores the loop from <dir> (or starts at version 1), then
//                                    steps a LoopCore while committing versions one after another,
//                                    saving each before printing "committed <v>"; after every
//                                    commit it stages the next set without committing it and
//                                    prints "staged <v+1>". After <n> commits it prints "idle" and
//                                    keeps stepping the loop until it is killed.
//   durability_probe <dir> report    restores, steps the loop once and prints
//                                    "active <v> used <v_used> staged <0|1> values_ok <0|1> versions <count>".
// Exit code 2 on a store error (message on stderr).

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "sintonia/controller/gain_book.h"
#include "sintonia/controller/gain_store.h"
#include "sintonia/controller/loop_core.h"

using namespace sintonia::controller;

namespace {

LoopSpec spec() {
  LoopSpec s;
  s.loop_id = "probe.pi";
  s.controller_class = ControllerClass::CTRL_PI;
  s.ts_s = 0.001;
  s.gain_names = {"rho", "varrho"};
  s.bounds = {{0.0, 1e9}, {0.0, 1e9}};
  s.u_min = -1e12;
  s.u_max = 1e12;
  return s;
}

std::vector<double> values_of(std::uint64_t v) { return {static_cast<double>(v), 0.5 * static_cast<double>(v)}; }

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: durability_probe <dir> run <n> | report\n");
    return 1;
  }
  try {
    GainStore store(argv[1]);
    GainBook book(spec(), values_of(1));
    store.restore(book);
    LoopCore core(spec(), book.active());
    const std::string mode = argv[2];
    if (mode == "report") {
      const LoopStep s = core.step(1.0, 0.0);
      const bool ok = book.active()->values == values_of(book.active()->version);
      std::printf("active %llu used %llu staged %d values_ok %d versions %zu\n",
                  static_cast<unsigned long long>(book.active()->version),
                  static_cast<unsigned long long>(s.version), book.staged() ? 1 : 0, ok ? 1 : 0,
                  book.history().size());
      return 0;
    }
    if (mode != "run" || argc < 4) {
      std::fprintf(stderr, "unknown mode\n");
      return 1;
    }
    const long n = std::atol(argv[3]);
    if (book.active()->version == 1) store.save(book);
    for (long i = 0; i < n; ++i) {
      const std::uint64_t next = book.last_version() + 1;
      if (!book.stage({book.spec().loop_id, book.active()->version, values_of(next)}).ok() || !book.commit().ok()) {
        std::fprintf(stderr, "commit failed\n");
        return 3;
      }
      store.save(book);
      core.offer(book.active());
      for (int k = 0; k < 10; ++k) core.step(1.0, 0.0);
      std::printf("committed %llu\n", static_cast<unsigned long long>(book.active()->version));
      // Staged but never committed: must be gone after a restart.
      book.stage({book.spec().loop_id, book.active()->version, values_of(book.last_version() + 1)});
      std::printf("staged %llu\n", static_cast<unsigned long long>(book.last_version() + 1));
      std::fflush(stdout);
    }
    std::printf("idle\n");
    std::fflush(stdout);
    for (;;) {
      core.step(1.0, 0.0);
      ::usleep(1000);
    }
  } catch (const StoreError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
}
