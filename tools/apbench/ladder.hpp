// apbench --ladder: the scale ladder (docs/benchmarks.md, "Scale ladder").
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace apsolve::bench {

// Sum of data[idx[i]] with random idx (apbench.cpp): 8-byte gathers per second.
double gather_rate(std::uint64_t elements, unsigned threads, int repeat);

struct LadderOptions {
  std::vector<std::uint32_t> states{100000, 1000000};
  std::string dir = ".";  // where the .fab files are written (and removed after each rung)
  unsigned threads = 1;
  bool families = true;   // also the traffic and portfolio rungs
};

int run_ladder(const LadderOptions& options);

}  // namespace apsolve::bench
