// apsolve --method <baseline> and apsolve --compare (docs/cli.md, "Baselines and --compare").
#include "cli/compare.hpp"

#include <unistd.h>

#include <cstdio>

#include <chrono>
#include <cmath>

#include <fmt/format.h>

#include "apsolve/errors.hpp"
#include "cli/measure.hpp"
#include "apsolve/limits.hpp"
#include "apsolve/solvers.hpp"

namespace apsolve::cli {

namespace {

// Per-method peak resident memory: each row reports the peak of its own method (the model,
// resident throughout, included); cli/measure.hpp says how.
using cli::peak_rss_bytes;
using cli::reset_peak_rss;

struct Row {
  std::string method, skipped;  // skipped: why it did not run ("" when it ran)
  double objective = NAN, seconds = 0;
  std::uint64_t states = 0, actions = 0, entries = 0, peak = 0;
  bool converged = false;
};

}  // namespace

// The solve's limits (the same --tolerance, caps, threads and stop flag as AP-PI), with the
// budget as the memory limit.
BaselineOptions make_baseline_options(const CommonOptions& common, const BaselineRun& run) {
  BaselineOptions o;
  o.limits = make_solve_options(common).limits;
  o.limits.memory_limit = run.budget;
  if (common.seed) o.seed = *common.seed;
  return o;
}

int run_baseline(const Model& model, const std::string& method, const CommonOptions& common,
                 const BaselineRun& run) {
  BaselineOptions bo = make_baseline_options(common, run);
  ProgressLine progress(common.progress || isatty(STDERR_FILENO));
  bo.limits.progress = [&](const Progress& p) { progress.update(p); };
  const BaselineResult res = solve_baseline(method, model, bo);
  progress.finish();
  const Outcome& o = res.outcome;
  if (o.status == Status::interrupted) return interrupted_exit();
  Solution sol = make_solution(model, {.method = res.method, .outcome = o, .bounds_optimum = false, .objective = res.objective,
                                       .values = res.values, .policy = res.policy});
  sol.extra = res.extra;
  sol.extra["evaluation_error_bound"] = o.error_bound;
  sol.extra["policy_exact"] = res.policy_exact;
  sol.extra["solved"] = {{"states", res.solved.states}, {"actions", res.solved.actions},
                         {"entries", res.solved.entries}, {"bytes", res.solved.bytes}};
  if (!run.output.empty()) write_solution(sol, model, run.output, run.budget);
  if (!run.dot.empty()) write_policy_dot(model, res.policy, run.dot, run.budget, run.quiet || run.output == "-");
  if (!run.quiet && run.output != "-") {
    print_model_summary(model, run.model_path);
    fmt::print("method      {} (baseline, Sec. 3)\n", res.method);
    if (res.extra.contains("macro_actions"))
      fmt::print("macro       {} macro-actions (open-loop c-persistent sequences of {} steps); "
                 "written policy {}\n", res.extra["macro_actions"].get<std::uint64_t>(),
                 model.period(), res.policy_exact ? "executes them exactly" : "is a closed-loop approximation");
    fmt::print("solved      {} states, {} (state, action) rows, {} transition entries ({})\n",
               res.solved.states, res.solved.actions, res.solved.entries, format_bytes(res.solved.bytes));
    fmt::print("status      {} after {} iteration(s), {:.3f} s\n",
               to_string(o.status), o.iterations, o.seconds);
    fmt::print("objective   {:.10g}   exact value of the produced policy under persistence "
               "(evaluation bound {:.3g})\n", res.objective, o.error_bound);
    print_values(model, res.values, run.show);
    if (!run.output.empty()) fmt::print("wrote       {}\n", run.output);
  }
  return o.converged() ? 0 : 1;
}

int run_compare(const Model& model, const CommonOptions& common, const BaselineRun& run) {
  using clock = std::chrono::steady_clock;
  std::vector<Row> rows;
  SolveOptions so = make_solve_options(common);
  so.limits.memory_limit = run.budget;  // the caller's --budget, else --memory-limit
  // One progress line per method (its name leads the line), on a terminal or with --progress.
  ProgressLine progress(common.progress || isatty(STDERR_FILENO));
  so.limits.progress = [&](const Progress& p) { progress.update(p); };
  {
    reset_peak_rss();
    const auto t0 = clock::now();
    const SolveResult r = solve_ap_pi(model, so);
    progress.finish();
    if (r.outcome.status == Status::interrupted) return interrupted_exit();
    Row row{"ap-pi", "", r.objective, std::chrono::duration<double>(clock::now() - t0).count(),
            model.num_states(), model.transitions.num_rows(), model.transitions.nnz(),
            peak_rss_bytes(), r.outcome.converged()};
    rows.push_back(row);
  }
  BaselineOptions bo = make_baseline_options(common, run);
  bo.limits.progress = so.limits.progress;
  for (const std::string& name : baseline_names()) {
    Row row;
    row.method = name;
    try {
      reset_peak_rss();
      const auto t0 = clock::now();
      const BaselineResult r = solve_baseline(name, model, bo);
      progress.finish();
      row.seconds = std::chrono::duration<double>(clock::now() - t0).count();
      row.objective = r.objective;
      row.states = r.solved.states, row.actions = r.solved.actions, row.entries = r.solved.entries;
      row.converged = r.outcome.converged();
      row.peak = peak_rss_bytes();
      if (r.outcome.status == Status::interrupted) return interrupted_exit();
    } catch (const ResourceError& e) {
      progress.finish();
      row.skipped = e.what();
    }
    rows.push_back(row);
  }

  const double ref = rows[0].objective;
  auto rel = [&](double gap) { return ref != 0 ? gap / std::abs(ref) : NAN; };
  if (!run.quiet && run.output != "-") {
    print_model_summary(model, run.model_path);
    fmt::print("{:<18} {:>14} {:>12} {:>9} {:>9} {:>10} {:>11} {:>9} {:>10}\n", "method", "objective",
               "gap", "gap %", "states", "actions", "entries", "time s", "peak MiB");
    for (const Row& r : rows) {
      if (!r.skipped.empty()) {
        fmt::print("{:<18} skipped: {}\n", r.method, r.skipped);
        continue;
      }
      const double gap = ref - r.objective;
      fmt::print("{:<18} {:>14.8g} {:>12.4g} {:>9.3f} {:>9} {:>10} {:>11} {:>9.3f} {:>10.1f}{}\n",
                 r.method, r.objective, gap, 100 * rel(gap), r.states, r.actions, r.entries,
                 r.seconds, r.peak / 1048576.0, r.converged ? "" : "  (not converged)");
    }
  }
  if (!run.output.empty()) {
    nlohmann::json out = {{"format", "ap-compare/1"}, {"model", model.name}, {"rows", nlohmann::json::array()}};
    for (const Row& r : rows) {
      nlohmann::json j = {{"method", r.method}};
      if (!r.skipped.empty()) {
        j["skipped"] = r.skipped;
      } else {
        const double gap = ref - r.objective, rg = rel(gap);
        j.update({{"objective", r.objective}, {"gap", gap},
                  {"relative_gap", std::isfinite(rg) ? nlohmann::json(rg) : nlohmann::json()},
                  {"states", r.states}, {"actions", r.actions}, {"entries", r.entries},
                  {"seconds", r.seconds}, {"peak_rss_bytes", r.peak}, {"converged", r.converged}});
      }
      out["rows"].push_back(j);
    }
    write_document(out, run.output, output_options());
    if (!run.quiet && run.output != "-") fmt::print("wrote       {}\n", run.output);
  }
  for (const Row& r : rows)
    if (r.skipped.empty() && !r.converged) return kExitNotConverged;
  return kExitSolved;
}

}  // namespace apsolve::cli
