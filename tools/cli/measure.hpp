// What the tools measure about their own runs: medians of repeated timings and the peak
// resident memory of one stretch of work (apsolve --compare, apbench, apcomplexity).
#pragma once
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "apsolve/operators.hpp"

namespace apsolve::cli {

// "entries% / candidates%": the share of the improvement's work that action elimination skipped.
inline std::string eliminated_share(const WorkCounts& w) {
  const auto pct = [](std::uint64_t skipped, std::uint64_t done) {
    return skipped + done ? 100.0 * double(skipped) / double(skipped + done) : 0.0;
  };
  return fmt::format("{:.0f}%/{:.0f}%", pct(w.eliminated_entries, w.improvement_entries),
                     pct(w.eliminated_candidates, w.improvement_candidates));
}

// The median, ignoring NaNs (NaN when nothing is left).
inline double median(std::vector<double> v) {
  std::erase_if(v, [](double x) { return std::isnan(x); });
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Median wall time of `repeat` calls of f.
template <class F>
double median_seconds(int repeat, F&& f) {
  std::vector<double> t;
  for (int i = 0; i < repeat; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  return median(std::move(t));
}

// Linux resets the high-water mark VmHWM when "5" is written to /proc/self/clear_refs, so a
// peak read after the reset is that of the work in between (what stays resident included).
// The heap an earlier run freed is handed back first (malloc_trim), or it would be counted.
void reset_peak_rss();
// VmHWM; elsewhere getrusage's process-wide peak.
std::uint64_t peak_rss_bytes();

}  // namespace apsolve::cli
