// apcomplexity's measurements: one method on one model (repeated, medians), the per-point
// kernels (evaluation cycle, optimality backup, improvement factored and plain) and the
// STREAM-like triad that the backup throughput is set against.
#pragma once
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "apsolve/model.hpp"

namespace apsolve::complexity {

// The methods every point runs, in table order.
const std::vector<std::string>& method_names();

struct RunConfig {
  double tolerance = 1e-6;       // certified bound every method solves to
  double cap_seconds = 60;       // per run: the stop flag is raised at the cap
  std::uint64_t budget = 0;      // bytes a method may build (memory estimate); 0: library default
  int repeat = 3;                // runs per measurement; the median is reported
  double repeat_below = 3;       // runs slower than this are not repeated
  double plain_max_ops = 2e10;   // |S||A|^2 L above this: the plain improvement is skipped
};

// One method at one point. status: "ok", "not-converged" or "skipped" (reason says why).
struct MethodRow {
  std::string method, status, reason;
  int repeats = 0;
  double total_s = NAN;            // median wall time to the tolerance
  double fastest_s = NAN;          // the fastest of the repeats (least disturbed by other load)
  double per_sweep_s = NAN;        // evaluation time / sweeps (direct, krylov: per linear solve)
  double per_improvement_s = NAN;  // improvement time / improvements (AP-PI only)
  double per_iteration_s = NAN;    // total / iterations
  std::uint64_t iterations = 0, sweeps = 0;
  std::uint64_t solved_states = 0, solved_rows = 0, solved_entries = 0, macro_actions = 0;
  double peak_mib = NAN;           // VmHWM of the run, reset before it (model included)
  double objective = NAN, bound = NAN;
};

MethodRow run_method(const std::string& method, const Model& model, const RunConfig& cfg);

// True when the library's own size estimate puts `method` over cfg.budget, so that running it
// only yields its refusal (instantly, before allocating).
bool refused_by_budget(const std::string& method, const Model& model, const RunConfig& cfg);

// Kernels of AP-PI at one point, single-threaded, medians of cfg.repeat.
struct KernelRow {
  std::uint64_t table_rows = 0;    // sum_t |S| X_t: value-table entries one cycle writes
  std::uint64_t cycle_entries = 0; // transition entries one evaluation cycle reads
  double cycle_s = NAN;            // one evaluation L-cycle T^pi_{L-1} ... T^pi_0
  double backup_phase_s = NAN;     // one optimality backup T*_t, averaged over the phases
  double backup_entries_per_s = NAN, backup_gbps = NAN;  // 20 bytes per transition entry
  double triad_fraction = NAN;     // backup GB/s over the run's triad GB/s
  double improve_s = NAN;          // factored Eq. 8 over all L phases, O(|S||A|)
  double improve_plain_s = NAN;    // plain Eq. 8 over all L phases, O(|S||A|^2)
  std::string plain_reason;        // why the plain improvement was skipped ("" if it ran)
  std::uint64_t plain_differences = 0;  // policy entries where plain and factored disagree
};

KernelRow run_kernels(const Model& model, const RunConfig& cfg, double triad_gbps);

// Single-threaded a[i] = b[i] + q c[i] over three arrays of `elements` doubles: GB/s counting
// 24 bytes per element (STREAM's convention), best of `repeat`.
double triad_gbps(std::uint64_t elements, int repeat);

}  // namespace apsolve::complexity
