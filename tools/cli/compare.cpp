// apsolve --method <baseline> and apsolve --compare (docs/cli.md, "Baselines and --compare").
#include "cli/compare.hpp"

#include <unistd.h>

#include <cstdio>

#include <cmath>

#include <fmt/format.h>

#include "apsolve/errors.hpp"
#include "apsolve/report.hpp"
#include "cli/measure.hpp"
#include "apsolve/limits.hpp"
#include "apsolve/solvers.hpp"

namespace apsolve::cli {

namespace {
nlohmann::json number_json(double v) { return std::isinf(v) ? nlohmann::json("inf") : nlohmann::json(v); }
}  // namespace

int run_baseline(const Model& model, const Request& request, const BaselineRun& run) {
  Request r = request;  // a progress line on a terminal or with --progress (run.progress)
  ProgressLine progress(run.progress || isatty(STDERR_FILENO));
  r.limits.progress = [&](const Progress& p) { progress.update(p); };
  const Answer a = solve(model, r, source_name(run.model_path));
  progress.finish();
  const Outcome& o = a.outcome;
  if (o.status == Status::interrupted) return interrupted_exit();
  const Solution& sol = a.solution;
  const std::uint64_t memory = request.budget.value_or(request.limits.memory_limit);
  if (!run.output.empty()) write_solution(sol, model, run.output, memory);
  if (!run.dot.empty()) write_policy_dot(model, sol.policy, run.dot, memory, run.quiet || run.output == "-");
  if (!run.report.empty()) write_solution_report(model, sol, run.model_path, run.report);
  if (!run.quiet && run.output != "-") {
    print_model_summary(model, run.model_path);
    fmt::print("method      {} (baseline, Sec. 3)\n", sol.method);
    if (sol.extra.contains("macro_actions"))
      fmt::print("macro       {} macro-actions (open-loop c-persistent sequences of {} steps); "
                 "written policy {}\n", sol.extra["macro_actions"].get<std::uint64_t>(),
                 model.period(), a.policy_exact ? "executes them exactly" : "is a closed-loop approximation");
    fmt::print("solved      {} states, {} (state, action) rows, {} transition entries ({})\n",
               a.solved.states, a.solved.actions, a.solved.entries, format_bytes(a.solved.bytes));
    fmt::print("status      {} after {} iteration(s), {:.3f} s\n",
               to_string(o.status), o.iterations, o.seconds);
    if (sol.extra.contains("search_cap") && sol.extra["search_cap"]["reached"].get<bool>())
      fmt::print("search      stopped at the default cap of {} evaluation sweeps ({} transition entries), "
                 "before no single change helped; raise it with --max-sweeps or --max-iterations\n",
                 sol.extra["search_cap"]["sweeps"].get<std::uint64_t>(), sol.extra["search_cap"]["entries"].get<std::uint64_t>());
    fmt::print("objective   {:.10g}   exact value of the produced policy under persistence "
               "(evaluation bound {:.3g})\n", sol.objective, o.error_bound);
    print_values(model, sol.values, run.show);
    if (!run.output.empty()) fmt::print("wrote       {}\n", run.output);
    if (!run.report.empty()) fmt::print("report      {}\n", run.report);
  }
  return o.converged() ? 0 : 1;
}

// Per-method peak resident memory: each row reports the peak of its own method (the model,
// resident throughout, included); cli/measure.hpp says how.
int run_compare(const Model& model, const Request& request, const BaselineRun& run) {
  Request r = request;  // one progress line, each method's name leading it
  ProgressLine progress(run.progress || isatty(STDERR_FILENO));
  r.limits.progress = [&](const Progress& p) { progress.update(p); };
  const Comparison c = compare(model, r, source_name(run.model_path), [&progress](bool start) -> std::uint64_t {
    if (start) reset_peak_rss();
    else progress.finish();
    return start ? 0 : peak_rss_bytes();
  });
  if (c.interrupted) return interrupted_exit();
  const std::vector<CompareRow>& rows = c.rows;

  const double ref = rows[0].objective;
  auto rel = [&](double gap) { return ref != 0 && std::isfinite(ref) ? gap / std::abs(ref) : NAN; };
  auto gap_of = [&](const CompareRow& r) { return ref == r.objective ? 0.0 : ref - r.objective; };  // inf - inf
  const bool property = request.property.has_value();
  if (!run.quiet && run.output != "-" && property) {
    auto number = [](double v) { return std::isinf(v) ? std::string("inf") : fmt::format("{:.10g}", v); };
    print_model_summary(model, run.model_path);
    fmt::print("property    {}\n", *request.property);
    fmt::print("{:<18} {:>14} {:>12} {:>27} {:>9} {:>10} {:>11} {:>9} {:>10}\n", "method", "result", "gap",
               "certified enclosure", "states", "actions", "entries", "time s", "peak MiB");
    for (const CompareRow& r : rows) {
      if (!r.skipped.empty()) {
        fmt::print("{:<18} skipped: {}\n", r.method, r.skipped);
        continue;
      }
      fmt::print("{:<18} {:>14} {:>12.4g} {:>27} {:>9} {:>10} {:>11} {:>9.3f} {:>10.1f}{}\n", r.method,
                 number(r.objective), gap_of(r), fmt::format("[{}, {}]", number(r.lower), number(r.upper)),
                 r.states, r.actions, r.entries, r.seconds, r.peak_bytes / 1048576.0,
                 r.converged ? "" : "  (not converged)");
    }
  }
  if (!run.quiet && run.output != "-" && !property) {
    print_model_summary(model, run.model_path);
    fmt::print("{:<18} {:>14} {:>12} {:>9} {:>9} {:>10} {:>11} {:>9} {:>10}\n", "method", "objective",
               "gap", "gap %", "states", "actions", "entries", "time s", "peak MiB");
    for (const CompareRow& r : rows) {
      if (!r.skipped.empty()) {
        fmt::print("{:<18} skipped: {}\n", r.method, r.skipped);
        continue;
      }
      const double gap = gap_of(r);
      fmt::print("{:<18} {:>14.8g} {:>12.4g} {:>9.3f} {:>9} {:>10} {:>11} {:>9.3f} {:>10.1f}{}\n",
                 r.method, r.objective, gap, 100 * rel(gap), r.states, r.actions, r.entries,
                 r.seconds, r.peak_bytes / 1048576.0, r.converged ? "" : "  (not converged)");
    }
  }
  if (!run.output.empty() || !run.report.empty()) {
    nlohmann::json out = {{"format", "ap-compare/1"}, {"model", model.name}, {"rows", nlohmann::json::array()}};
    if (property) out["property"] = *request.property;
    for (const CompareRow& r : rows) {
      nlohmann::json j = {{"method", r.method}};
      if (!r.skipped.empty()) {
        j["skipped"] = r.skipped;
      } else {
        const double gap = gap_of(r), rg = rel(gap);
        j.update({{"objective", number_json(r.objective)}, {"gap", std::isfinite(gap) ? nlohmann::json(gap) : nlohmann::json()},
                  {"relative_gap", std::isfinite(rg) ? nlohmann::json(rg) : nlohmann::json()},
                  {"states", r.states}, {"actions", r.actions}, {"entries", r.entries},
                  {"seconds", r.seconds}, {"peak_rss_bytes", r.peak_bytes}, {"converged", r.converged}});
      }
      if (property && r.skipped.empty()) j["bounds"] = nlohmann::json::array({number_json(r.lower), number_json(r.upper)});
      out["rows"].push_back(j);
    }
    if (!run.output.empty()) write_document(out, run.output, output_options());
    if (!run.report.empty()) write_solution_report(model, c.reference, run.model_path, run.report, std::move(out));
    if (!run.quiet && run.output != "-" && !run.output.empty()) fmt::print("wrote       {}\n", run.output);
    if (!run.quiet && run.output != "-" && !run.report.empty()) fmt::print("report      {}\n", run.report);
  }
  for (const CompareRow& r : rows)
    if (r.skipped.empty() && !r.converged) return kExitNotConverged;
  return kExitSolved;
}

}  // namespace apsolve::cli
