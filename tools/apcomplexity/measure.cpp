#include "measure.hpp"

#include <malloc.h>
#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <mutex>
#include <thread>

#include <fmt/format.h>

#include "apsolve/baselines.hpp"
#include "cli/measure.hpp"
#include "apsolve/errors.hpp"
#include "apsolve/limits.hpp"
#include "apsolve/operators.hpp"
#include "apsolve/solvers.hpp"

namespace apsolve::complexity {

namespace {

using clock_type = std::chrono::steady_clock;

double since(clock_type::time_point t0) {
  return std::chrono::duration<double>(clock_type::now() - t0).count();
}

using cli::median;
using cli::median_seconds;
using cli::peak_rss_bytes;
using cli::reset_peak_rss;

// Raises `stop` once `seconds` have passed, unless destroyed first: the per-run time cap.
class Deadline {
public:
  explicit Deadline(double seconds)
      : thread_([this, seconds] {
          std::unique_lock lock(mutex_);
          if (!cv_.wait_for(lock, std::chrono::duration<double>(seconds), [this] { return done_; }))
            stop_.store(true);
        }) {}
  ~Deadline() {
    {
      std::lock_guard lock(mutex_);
      done_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
  const std::atomic<bool>* flag() const { return &stop_; }
  bool fired() const { return stop_.load(); }

private:
  std::atomic<bool> stop_{false};
  std::mutex mutex_;
  std::condition_variable cv_;
  bool done_ = false;
  std::thread thread_;
};

// One run of one method; fills everything but `repeats`.
MethodRow run_once(const std::string& method, const Model& model, const RunConfig& cfg) {
  MethodRow row;
  row.method = method;
  Deadline deadline(cfg.cap_seconds);
  reset_peak_rss();
  const auto t0 = clock_type::now();
  bool converged = false;
  try {
    if (method.rfind("ap-", 0) == 0) {
      SolveOptions o;
      o.limits.tolerance = cfg.tolerance;
      o.limits.threads = 1;  // every method single-threaded, so the numbers compare
      o.limits.memory_limit = cfg.budget;
      o.limits.stop = deadline.flag();
      const bool vi = method == "ap-vi";
      if (!vi) o.evaluation = *parse_evaluation(method.substr(std::string("ap-pi/").size()));
      const SolveResult r = vi ? solve_ap_vi(model, o) : solve_ap_pi(model, o);
      row.total_s = since(t0);
      const Outcome& out = r.outcome;
      converged = out.converged();
      row.iterations = out.iterations, row.sweeps = out.sweeps;
      if (out.sweeps) row.per_sweep_s = (vi ? out.seconds : r.evaluation_seconds) / double(out.sweeps);
      if (!vi && out.iterations) row.per_improvement_s = r.improvement_seconds / double(out.iterations);
      row.solved_states = model.num_states(), row.solved_rows = model.transitions.num_rows();
      row.solved_entries = model.transitions.nnz();
      row.objective = r.objective, row.bound = r.outcome.error_bound;
    } else {
      BaselineOptions o;
      o.limits.tolerance = cfg.tolerance;
      o.limits.memory_limit = cfg.budget;
      o.limits.threads = 1;
      o.limits.stop = deadline.flag();
      const BaselineResult r = solve_baseline(method, model, o);
      row.total_s = since(t0);
      converged = r.outcome.converged();
      row.iterations = r.outcome.iterations;
      row.solved_states = r.solved.states, row.solved_rows = r.solved.actions;
      row.solved_entries = r.solved.entries;
      if (r.extra.contains("macro_actions")) row.macro_actions = r.extra["macro_actions"].get<std::uint64_t>();
      row.objective = r.objective, row.bound = r.outcome.error_bound;
    }
  } catch (const ResourceError& e) {  // refused before allocating: over the budget
    row.status = "skipped";
    row.reason = fmt::format("over budget: {}", e.what());
    return row;
  }
  row.peak_mib = double(peak_rss_bytes()) / 1048576.0;
  if (row.iterations) row.per_iteration_s = row.total_s / double(row.iterations);
  if (deadline.fired()) {
    row.status = "skipped";
    row.reason = fmt::format("time cap: stopped after {:.1f} s (cap {:g} s)", row.total_s, cfg.cap_seconds);
  } else {
    row.status = converged ? "ok" : "not-converged";
  }
  return row;
}

}  // namespace

const std::vector<std::string>& method_names() {
  static const std::vector<std::string> names{"ap-pi/sweeps", "ap-pi/direct", "ap-pi/krylov", "ap-pi/auto",
                                              "ap-vi",        "exhaustive",   "augmented",    "augmented-history",
                                              "naive"};
  return names;
}

MethodRow run_method(const std::string& method, const Model& model, const RunConfig& cfg) {
  std::vector<MethodRow> runs{run_once(method, model, cfg)};
  while (runs.back().status == "ok" && int(runs.size()) < cfg.repeat && runs.back().total_s < cfg.repeat_below)
    runs.push_back(run_once(method, model, cfg));
  if (runs.back().status != "ok") return runs.back();  // a skip in a repeat voids the point
  MethodRow row = runs.front();
  row.repeats = int(runs.size());
  auto med = [&](double MethodRow::*field) {
    std::vector<double> v;
    for (const MethodRow& r : runs) v.push_back(r.*field);
    return median(v);
  };
  row.total_s = med(&MethodRow::total_s);
  for (const MethodRow& r : runs) row.fastest_s = std::isnan(row.fastest_s) ? r.total_s : std::min(row.fastest_s, r.total_s);
  row.per_sweep_s = med(&MethodRow::per_sweep_s);
  row.per_improvement_s = med(&MethodRow::per_improvement_s);
  row.per_iteration_s = med(&MethodRow::per_iteration_s);
  for (const MethodRow& r : runs) row.peak_mib = std::max(row.peak_mib, r.peak_mib);
  return row;
}

bool refused_by_budget(const std::string& method, const Model& model, const RunConfig& cfg) {
  const std::uint64_t budget = memory_limit_or_default(cfg.budget);
  if (method == "exhaustive")
    return macro_action_count(model) > kMaxActions || exhaustive_size(model).bytes > budget;
  if (method == "augmented") return augmented_size(model).bytes > budget;
  if (method == "augmented-history") return augmented_history_size(model).bytes > budget;
  return false;
}

KernelRow run_kernels(const Model& model, const RunConfig& cfg, double triad) {
  KernelRow k;
  const std::uint32_t L = model.period(), S = model.num_states(), A = model.num_actions();
  PhaseOperators ops(model, 1);
  ValueTables W = ops.layout().zero_tables();
  for (int i = 0; i < 3; ++i) ops.optimal_cycle(W);  // realistic values, warm caches
  PeriodicPolicy pi = TableLayout(model.schedule, S).initial_policy();
  const TransitionMatrix& P = model.transitions;
  for (std::uint32_t t = 0; t < L; ++t)
    for (std::uint32_t s = 0, X = model.schedule.fixed_count(t); s < S; ++s)
      for (std::uint32_t x = 0; x < X; ++x) {
        const std::uint64_t r = model.row(s, pi.actions[t][std::uint64_t{s} * X + x]);
        k.cycle_entries += P.row_start()[r + 1] - P.row_start()[r];
        ++k.table_rows;
      }
  SelectedRows rows;  // what the solver's sweeps read from their second cycle on
  const bool copied = ops.select_rows(pi, rows, memory_limit_or_default(cfg.budget));
  k.cycle_s = median_seconds(cfg.repeat, [&] { ops.evaluation_cycle(pi, W, copied ? &rows : nullptr); });
  k.backup_phase_s = median_seconds(cfg.repeat, [&] { ops.optimal_cycle(W); }) / L;
  k.backup_entries_per_s = double(model.transitions.nnz()) / k.backup_phase_s;
  k.backup_gbps = k.backup_entries_per_s * (4 + 8 + 8) / 1e9;  // column, probability, value
  k.triad_fraction = k.backup_gbps / triad;

  PeriodicPolicy factored = pi;
  k.improve_s = median_seconds(cfg.repeat, [&] {
    for (std::uint32_t t = 0; t < L; ++t) ops.improve_phase(t, W, factored, 0.0, false);
  });
  const double ops_plain = double(S) * double(A) * double(A) * double(L);
  if (ops_plain > cfg.plain_max_ops) {
    k.plain_reason = fmt::format("|S||A|^2 L = {:.3g} > {:.3g}", ops_plain, cfg.plain_max_ops);
    return k;
  }
  PeriodicPolicy plain = pi;
  auto run_plain = [&] {
    for (std::uint32_t t = 0; t < L; ++t) ops.improve_phase_plain(t, W, plain);
  };
  const double first = median_seconds(1, run_plain);
  k.improve_plain_s = first < cfg.repeat_below ? median_seconds(cfg.repeat, run_plain) : first;
  for (std::uint32_t t = 0; t < L; ++t)
    for (std::size_t i = 0; i < plain.actions[t].size(); ++i)
      k.plain_differences += plain.actions[t][i] != factored.actions[t][i];
  return k;
}

double triad_gbps(std::uint64_t elements, int repeat) {
  std::vector<double> a(elements, 0.0), b(elements, 1.0), c(elements, 2.0);
  const double q = 3.0;
  double best = 0;
  for (int r = 0; r < std::max(repeat, 2); ++r) {  // the first pass also faults the pages in
    const auto t0 = clock_type::now();
    for (std::uint64_t i = 0; i < elements; ++i) a[i] = b[i] + q * c[i];
    const double s = since(t0);
    if (r > 0) best = std::max(best, 24.0 * double(elements) / s / 1e9);
    std::swap(a, b);  // keeps the compiler from hoisting the loop
  }
  volatile double sink = a[elements / 2];
  (void)sink;
  return best;
}


}  // namespace apsolve::complexity
