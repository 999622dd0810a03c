// apbench: the core benchmark. On a model with >= 10^6 (s,a) pairs it measures
//   - this machine's random-gather bound (8-byte gathers/s) over an array as large as the
//     value table the backups read, and over a DRAM-sized array, in the same run;
//   - backup throughput (transition entries/s, GB/s) of the one kernel, and its fraction of
//     the gather bound, single-threaded and with all threads;
//   - improvement time per phase (factored Eq. 8), and the plain O(|S||A|^2) Eq. 8 on one phase;
//   - total solve time per evaluation method (sweeps, direct, krylov) and for AP-VI.
// Figures are medians of --repeat runs. It prints; nothing here is a timed test.

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "apsolve/errors.hpp"
#include "apsolve/format.hpp"
#include "apsolve/generators.hpp"
#include "apsolve/operators.hpp"
#include "apsolve/properties.hpp"
#include "apsolve/solvers.hpp"
#include "cli/common.hpp"
#include "cli/measure.hpp"
#include "apbench/ladder.hpp"  // tools/apbench/: the scale ladder

using namespace apsolve;

namespace {

using clock_type = std::chrono::steady_clock;

using cli::median;
using cli::median_seconds;

double peak_rss_bytes() { return double(cli::peak_rss_bytes()); }

// The model with each pair unavailable with probability `fraction` (its row emptied, reward
// 0), every state keeping its action 0: state-dependent choices for the mask figure.
Model with_unavailable(const Model& m, double fraction, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  Model out = m;
  const std::uint64_t A = m.num_actions(), rows = m.transitions.num_rows();
  out.available.assign(rows, true);
  for (std::uint64_t r = 0; r < rows; ++r)
    if (r % A != 0 && double(rng() >> 11) * 0x1.0p-53 < fraction) out.available[r] = false;
  const TransitionMatrix& P = m.transitions;
  TransitionMatrix::Arrays Q;
  Q.group_start = P.group_start();
  Q.row_start.reserve(rows + 1);
  for (std::uint64_t r = 0; r < rows; ++r) {
    if (out.available[r]) {
      Q.column.insert(Q.column.end(), P.column().begin() + P.row_start()[r], P.column().begin() + P.row_start()[r + 1]);
      Q.value.insert(Q.value.end(), P.value().begin() + P.row_start()[r], P.value().begin() + P.row_start()[r + 1]);
    } else {
      out.reward[r] = 0.0;
    }
    Q.row_start.push_back(Q.column.size());
  }
  out.transitions = TransitionMatrix::from_checked_arrays(std::move(Q));  // rows of a checked matrix
  return out;
}

}  // namespace

// Sum of data[idx[i]] with random idx: the cost model of a sparse backup's gathers.
double bench::gather_rate(std::uint64_t elements, unsigned threads, int repeat) {
  std::vector<double> data(elements, 1.0);
  const std::uint64_t n = std::max<std::uint64_t>(elements, 1u << 24);
  std::vector<std::uint32_t> idx(n);
  std::mt19937_64 rng(7);
  for (auto& i : idx) i = static_cast<std::uint32_t>(rng() % elements);
  volatile double sink = 0;
  const double secs = median_seconds(repeat, [&] {
    double acc = 0;
#pragma omp parallel for num_threads(threads) reduction(+ : acc) schedule(static)
    for (std::int64_t i = 0; i < std::int64_t(n); ++i) acc += data[idx[i]];
    sink = sink + acc;
  });
  return double(n) / secs;
}

using bench::gather_rate;

namespace {
// Property solves (issue 30's speed target: Pmax [F] and Rmin [F] within 3x the default
// discounted AP-PI solve to the same tolerance; Pmin and Rmax beside them, so that none
// regresses unseen), on the same model in the same run. The goal
// is the model's "goal" label, else its last state; R[F] takes |R| where rewards are negative.
void print_property_solves(const Model& model, unsigned threads) {
  Model m = model;
  const bool labelled = std::any_of(m.labels.begin(), m.labels.end(), [](const Label& l) { return l.name == "goal"; });
  if (!labelled) m.labels.push_back({"goal", {m.num_states() - 1}});
  bool negative = false;
  for (double& r : m.reward) negative = negative || r < 0, r = std::abs(r);
  SolveOptions o;
  o.limits.tolerance = 1e-6;
  o.limits.threads = threads;
  const SolveResult d = solve_ap_pi(model, o);
  fmt::print("\nproperties to 1e-6 (goal: {}{}), against the default AP-PI solve ({:.3f} s, {})\n",
             labelled ? "the label \"goal\"" : "state " + m.states.back(), negative ? "; R[F] with |R|" : "",
             d.outcome.seconds, to_string(d.outcome.status));
  fmt::print("  {:<22} {:>10} {:>8} {:>8} {:>28}  {}\n", "property", "seconds", "x AP-PI", "sweeps", "enclosure", "status");
  for (const char* text :
       {"Pmax=? [ F \"goal\" ]", "Pmin=? [ F \"goal\" ]", "Rmin=? [ F \"goal\" ]", "Rmax=? [ F \"goal\" ]"}) {
    PropertyOptions po;
    po.limits = o.limits;
    try {
      const PropertyResult r = check_property(m, text, po);
      fmt::print("  {:<22} {:>10.3f} {:>8.2f} {:>8} {:>28}  {}\n", text, r.outcome.seconds,
                 r.outcome.seconds / std::max(d.outcome.seconds, 1e-9), r.outcome.sweeps,
                 fmt::format("[{:.8g}, {:.8g}]", r.lower, r.upper), to_string(r.outcome.status));
    } catch (const ResourceError& e) {
      fmt::print("  {:<22} skipped: {}\n", text, e.what());
    }
  }
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"apsolve core benchmark: gather bound, backup throughput, improvement, solve times", "apbench"};
  std::string model_path;
  std::uint32_t capacity = 3;
  int repeat = 3;
  unsigned threads = cli::default_threads();
  bool quick = false;
  app.add_option("--model", model_path, "fa-mdp/1 model (default: apgen traffic --capacity 3, 1,048,576 pairs)");
  app.add_option("--capacity", capacity, "queue capacity of the default traffic model");
  app.add_option("--repeat", repeat, "repetitions per figure (median reported)")->check(CLI::PositiveNumber);
  app.add_option("--threads", threads, "threads for the parallel figures");
  app.add_flag("--quick", quick, "small model, one repetition (seconds; for CI)");
  bench::LadderOptions ladder;
  bool run_ladder = false;
  app.add_option("--ladder", ladder.states, "run the scale ladder instead: random rungs at these "
                 "numbers of states (e.g. 100000,1000000), then traffic and portfolio")
      ->delimiter(',')->each([&](const std::string&) { run_ladder = true; });
  app.add_option("--ladder-dir", ladder.dir, "where the ladder writes its model files");
  app.add_flag("!--no-families", ladder.families, "ladder: only the random rungs");
  CLI11_PARSE_OR_USAGE(app, argc, argv);
  return cli::guarded_main([&] {
    if (run_ladder) {
      ladder.threads = threads;
      return bench::run_ladder(ladder);
    }
    if (quick) capacity = std::min(capacity, 1u), repeat = 1;
    TrafficOptions to;
    to.capacity = capacity;
    const Model model = model_path.empty() ? make_traffic(to) : load_model(model_path);
    const std::uint32_t L = model.period(), S = model.num_states(), A = model.num_actions();
    std::uint64_t table = 0;
    for (std::uint32_t t = 0; t < L; ++t) table += std::uint64_t{S} * model.schedule.fixed_count(t);
    fmt::print("model     {}: {} states, {} actions, {} pairs, {} entries, L = {}, value tables {} doubles\n",
               model_path.empty() ? fmt::format("traffic --capacity {}", capacity) : model_path, S, A,
               std::uint64_t{S} * A, model.transitions.nnz(), L, table);
    fmt::print("threads   {} (1-thread and {}-thread figures)\n\n", threads, threads);

    // Peak memory of a plain AP-PI solve against the transitions plus the value tables.
    {
      const double before = peak_rss_bytes();
      SolveOptions o;
      o.limits.tolerance = 1e-6;
      o.limits.threads = threads;
      (void)solve_ap_pi(model, o);
      const double peak = peak_rss_bytes();
      const double base = double(model.bytes()), tables = double(value_table_bytes(model));
      fmt::print("memory    peak RSS {:.1f} MiB after the solve ({:.1f} MiB before it); transitions + rewards {:.1f} MiB, "
                 "value + policy tables {:.1f} MiB: peak / (model + tables) = {:.2f}\n\n",
                 peak / 1048576, before / 1048576, base / 1048576, tables / 1048576, peak / (base + tables));
    }

    // Gather bounds, measured now, on this machine.
    std::uint64_t largest_table = 0;
    for (std::uint32_t t = 0; t < L; ++t)
      largest_table = std::max<std::uint64_t>(largest_table, std::uint64_t{S} * model.schedule.fixed_count(t));
    const double g_table_1 = gather_rate(largest_table, 1, repeat);
    const double g_table_n = gather_rate(largest_table, threads, repeat);
    const double g_dram_1 = gather_rate(quick ? 1u << 22 : 1u << 25, 1, repeat);
    fmt::print("gather bound   table-sized ({} doubles): {:.1f} M/s (1 thread), {:.1f} M/s ({} threads); "
               "DRAM-sized (256 MiB): {:.1f} M/s (1 thread)\n",
               largest_table, g_table_1 / 1e6, g_table_n / 1e6, threads, g_dram_1 / 1e6);

    // Backup throughput: the optimality backup touches every entry once per phase.
    const double nnz = double(model.transitions.nnz());
    const double bytes_per_entry = 4 + 8 + 8;  // column, probability, gathered value
    double backup_rate[2] = {0, 0};
    for (unsigned th : {1u, threads}) {
      PhaseOperators ops(model, th);
      ValueTables W = ops.layout().zero_tables();
      PhaseOperators::Workspace ws = ops.workspace();
      ops.optimal_cycle(W, ws);
      const double secs = median_seconds(repeat, [&] { ops.optimal_cycle(W, ws); }) / L;
      const double rate = nnz / secs;
      backup_rate[th == 1 ? 0 : 1] = rate;
      const double bound = th == 1 ? g_table_1 : g_table_n;
      fmt::print("backup (T*_t)  {} thread(s): {:.1f} M entries/s, {:.2f} GB/s, {:.0f}% of the table-sized gather bound, "
                 "{:.0f}% of {} x the DRAM gather bound, {:.1f} ms per phase\n",
                 th, rate / 1e6, rate * bytes_per_entry / 1e9, 100 * rate / bound,
                 100 * rate / (g_dram_1 * th), th, secs * 1e3);
    }
    // The evaluation cycle T^pi at the same thread counts: its rate per entry against the
    // backup's is what the default sweeps spend their time in (issue: "the evaluation sweep").
    PeriodicPolicy pi = TableLayout(model.schedule, S).initial_policy();
    std::uint64_t eval_entries = 0;
    for (std::uint32_t t = 0; t < L; ++t)
      for (std::uint32_t s = 0; s < S; ++s)
        for (std::uint32_t x = 0, X = model.schedule.fixed_count(t); x < X; ++x) {
          const std::uint64_t r = model.row(s, pi.actions[t][std::uint64_t{s} * X + x]);
          eval_entries += model.transitions.row_start()[r + 1] - model.transitions.row_start()[r];
        }
    // Before: the sweep reads the selected rows where they sit in the model (one of |A| per
    // group, prefetched ahead). After: from the contiguous copy select_rows builds once per
    // policy, through the same kernel; the copy's build time is printed beside it.
    for (unsigned th : {1u, threads}) {
      PhaseOperators eops(model, th);
      ValueTables EW = eops.layout().zero_tables();
      PhaseOperators::Workspace ews = eops.workspace();
      for (int i = 0; i < 3; ++i) eops.optimal_cycle(EW, ews);
      SelectedRows rows;
      const double build = median_seconds(repeat, [&] { eops.select_rows(pi, rows, ~std::uint64_t{0}); });
      // Interleaved, so that a shared machine's load shifts both alike; medians of each.
      std::vector<double> model_s, copy_s;
      for (int i = 0; i < std::max(repeat, 3); ++i) {
        model_s.push_back(median_seconds(1, [&] { eops.evaluation_cycle(pi, EW, ews); }));
        copy_s.push_back(median_seconds(1, [&] { eops.evaluation_cycle(pi, EW, ews, &rows); }));
      }
      const double in_model = median(model_s), copied = median(copy_s);
      const double backup = backup_rate[th == 1 ? 0 : 1];
      for (const auto& [what, secs] : {std::pair{"rows in the model", in_model}, std::pair{"selected rows copied", copied}}) {
        const double rate = double(eval_entries) / secs;
        fmt::print("evaluation     {} thread(s), {:<20}: one L-cycle of T^pi_t {:.1f} ms, {:.1f} M entries/s over the {} "
                   "rows the policy selects ({:.0f}% of the backup's rate per entry)\n",
                   th, what, secs * 1e3, rate / 1e6, table, 100 * rate / backup);
      }
      fmt::print("               {} thread(s): building the copy takes {:.1f} ms ({:.2f} cycles from the model)\n", th,
                 build * 1e3, build / in_model);
    }
    PhaseOperators ops(model, threads);
    ValueTables W = ops.layout().zero_tables();
    PhaseOperators::Workspace ws = ops.workspace();
    for (int i = 0; i < 3; ++i) ops.optimal_cycle(W, ws);

    // Improvement per phase (factored), and Eq. 8 written plainly on one phase.
    std::string per_phase;
    double total_imp = 0;
    for (std::uint32_t t = 0; t < L; ++t) {
      const double s = median_seconds(repeat, [&] { ops.improve_phase(t, W, pi, 0.0, true, ws); });
      total_imp += s;
      per_phase += fmt::format("{}{:.1f}", t ? " " : "", s * 1e3);
    }
    fmt::print("improvement    factored Eq. 8 per phase (ms): {} (total {:.1f} ms)\n", per_phase, total_imp * 1e3);
    {
      const std::uint32_t t = L > 1 ? 1 : 0;
      PeriodicPolicy plain = pi;
      const double s = median_seconds(1, [&] { ops.improve_phase_plain(t, W, plain, ws); });
      const double f = median_seconds(repeat, [&] { ops.improve_phase(t, W, pi, 0.0, false, ws); });
      fmt::print("               plain O(|S||A|^2) Eq. 8 on phase {}: {:.1f} ms ({:.1f}x the factored {:.1f} ms)\n",
                 t, s * 1e3, s / f, f * 1e3);
    }
    {
      // State-dependent choices: the same model with a quarter of its pairs unavailable, in the
      // same run, interleaved. The mask costs one pass over each state's Q row and a released
      // hold one max over it (once per state), so a phase stays O(|S||A|): the figures per pair
      // should be close (the masked model also skips the empty rows' backups).
      const Model masked = with_unavailable(model, 0.25, 7);
      const PhaseOperators mops(masked, threads);
      ValueTables MW = mops.layout().zero_tables();
      PhaseOperators::Workspace mws = mops.workspace();
      for (int i = 0; i < 3; ++i) mops.optimal_cycle(MW, mws);
      PeriodicPolicy mpi = mops.layout().initial_policy();
      mops.layout().make_available(masked, mpi);
      std::uint64_t released = 0;
      for (std::uint32_t t = 0; t < L; ++t)
        for (std::uint32_t s = 0; s < S; ++s)
          for (std::uint32_t x = 0, X = masked.schedule.fixed_count(t); x < X; ++x) released += hold_released(masked, t, s, x);
      std::vector<double> plain_s, masked_s;
      for (int i = 0; i < std::max(repeat, 3); ++i) {
        plain_s.push_back(median_seconds(1, [&] { for (std::uint32_t t = 0; t < L; ++t) ops.improve_phase(t, W, pi, 0.0, true, ws); }));
        masked_s.push_back(median_seconds(1, [&] { for (std::uint32_t t = 0; t < L; ++t) mops.improve_phase(t, MW, mpi, 0.0, true, mws); }));
      }
      const double pairs = double(masked.transitions.num_rows()) * L;
      fmt::print("masks          factored Eq. 8, all {} phases: {:.1f} ms without a mask, {:.1f} ms with 25% of the pairs "
                 "unavailable ({:.1f} vs {:.1f} ns per (phase, s, a); {} of {} held (t, s, x) released; {} vs {} entries)\n",
                 L, median(plain_s) * 1e3, median(masked_s) * 1e3, median(plain_s) / pairs * 1e9,
                 median(masked_s) / pairs * 1e9, released, mops.layout().entries(), model.transitions.nnz(),
                 masked.transitions.nnz());
    }

    // Total solve times.
    fmt::print("\nsolve to a certified bound of 1e-6 (+e: with action elimination)\n");
    // elim: the share of the improvement's entries (and candidates) that action elimination skipped.
    fmt::print("  {:<16} {:>10} {:>7} {:>8} {:>14} {:>11} {:>13}  {}\n", "method", "seconds", "iters", "sweeps", "objective",
               "bound", "elim entr/cand", "status");
    struct M { const char* name; bool vi; Evaluation ev; bool elimination; };
    for (const M m : {M{"ap-pi/sweeps", false, Evaluation::sweeps, false}, M{"ap-pi/sweeps +e", false, Evaluation::sweeps, true},
                      M{"ap-pi/krylov", false, Evaluation::krylov, false}, M{"ap-pi/direct", false, Evaluation::direct, false},
                      M{"ap-vi", true, Evaluation::automatic, false}}) {
      SolveOptions o;
      o.limits.tolerance = 1e-6;
      o.evaluation = m.ev;  // AP-VI has none: automatic, which it accepts
      o.elimination = m.elimination;
      o.limits.threads = threads;
      SolveResult r;
      try {
        r = m.vi ? solve_ap_vi(model, o) : solve_ap_pi(model, o);
      } catch (const ResourceError& e) {  // the direct solve refuses systems that fill in too much
        fmt::print("  {:<16} skipped: {}\n", m.name, e.what());
        continue;
      }
      const Outcome& out = r.outcome;
      fmt::print("  {:<16} {:>10.3f} {:>7} {:>8} {:>14.8f} {:>11.2e} {:>13}  {}\n", m.name, out.seconds, out.iterations,
                 out.sweeps, r.objective, out.error_bound, cli::eliminated_share(r.work), to_string(out.status));
    }
    print_property_solves(model, threads);
    return 0;
  });
}
