// The scale ladder. Each rung is generated straight into the binary container, loaded back,
// and solved by AP-PI at tolerance 1e-3, in this process, one stage at a time, with the peak
// resident memory of each stage (the high-water mark is reset between stages). Entries per
// second count what the solve touched: every evaluation cycle visits L phases x S rows of the
// policy, every improvement L x nnz entries less those action elimination skipped (its share is printed); the random-gather bound is measured in the same run.
// The load's peak is counted above what the process held before it (code, libraries, pools).
#include "ladder.hpp"

#include <chrono>
#include <filesystem>
#include <functional>
#include <string>

#include <fmt/format.h>

#include "apsolve/format.hpp"
#include "apsolve/generators.hpp"
#include "apsolve/solvers.hpp"
#include "cli/measure.hpp"

namespace apsolve::bench {

namespace {

namespace fs = std::filesystem;
using clock_type = std::chrono::steady_clock;

double since(clock_type::time_point t0) {
  return std::chrono::duration<double>(clock_type::now() - t0).count();
}
double mib(double bytes) { return bytes / 1048576.0; }

struct Rung {
  std::string label;
  std::function<ModelSize()> size;
  std::function<void(ModelSink&)> emit;
};

void run_rung(const Rung& rung, const LadderOptions& o) {
  const fs::path file = fs::path(o.dir) / "apbench-ladder.fab";
  cli::reset_peak_rss();
  auto t0 = clock_type::now();
  const ModelSize z = rung.size();
  const std::uint64_t S = z.states, pairs = z.pairs, nnz = z.nnz;
  {
    const auto writer = model_writer(file, z);  // streamed: the model is never held
    rung.emit(*writer);
  }
  const double gen_s = since(t0), gen_peak = double(cli::peak_rss_bytes());
  const double file_bytes = double(fs::file_size(file));

  cli::reset_peak_rss();
  const double before = double(cli::peak_rss_bytes());  // the process without a model
  t0 = clock_type::now();
  const Model m = load_model(file);
  const double load_s = since(t0), load_peak = double(cli::peak_rss_bytes()) - before;
  fs::remove(file);
  const double model_bytes = double(m.bytes());

  cli::reset_peak_rss();
  SolveOptions so;
  so.limits.tolerance = 1e-3;
  so.limits.threads = o.threads;
  const SolveResult r = solve_ap_pi(m, so);
  const Outcome& out = r.outcome;
  const double solve_peak = double(cli::peak_rss_bytes());
  const double L = m.period(), k = double(nnz) / double(pairs);
  // What the improvements read: their full nnz less what action elimination skipped.
  const double entries = double(out.sweeps) * L * double(S) * k + double(out.iterations) * L * double(nnz) -
                         double(r.work.eliminated_entries);
  const double per_core = entries / out.seconds / o.threads;
  const double g1 = gather_rate(S, 1, 3), gn = gather_rate(S, o.threads, 3);
  fmt::print("{:<28} {:>9} {:>10} {:>11} | {:>6.1f} {:>8.1f} {:>6.0f} | {:>6.2f} {:>8.1f} {:>8.1f} {:>5.2f} | "
             "{:>7.2f} {:>5} {:>6} {:>8.0f} {:>8.1f} {:>13} | {:>6.0f} {:>6.0f} {:>4.0f}%  {}\n",
             rung.label, S, pairs, nnz, gen_s, mib(gen_peak), mib(file_bytes), load_s,
             mib(model_bytes), mib(load_peak), load_peak / model_bytes, out.seconds, out.iterations,
             out.sweeps, per_core / 1e6, mib(solve_peak), cli::eliminated_share(r.work), g1 / 1e6, gn / 1e6,
             100.0 * per_core * o.threads / gn, out.converged() ? "converged" : "NOT CONVERGED");
  std::fflush(stdout);
}

}  // namespace

int run_ladder(const LadderOptions& o) {
  std::vector<Rung> rungs;
  for (const std::uint32_t states : o.states) {
    // 5 joint actions and 20 successors a pair; c = (1, 2) adds a one-valued factor held for
    // two steps, so that L = 2 with the same 5 actions and entries as c = 1.
    for (const bool two : {false, true}) {
      RandomOptions ro;
      ro.states = states;
      ro.sizes = two ? std::vector<std::uint32_t>{5, 1} : std::vector<std::uint32_t>{5};
      ro.persistence = two ? std::vector<std::uint32_t>{1, 2} : std::vector<std::uint32_t>{1};
      ro.successors = 20;
      ro.discount = 0.9;
      rungs.push_back({fmt::format("random c={}", two ? "(1,2) L=2" : "1"), [ro] { return random_size(ro); },
                       [ro](ModelSink& sink) { generate_random(ro, sink); }});
    }
  }
  if (o.families) {
    TrafficOptions to;
    to.capacity = 3;
    rungs.push_back({"traffic 2x2 capacity 3", [to] { return traffic_size(to); },
                     [to](ModelSink& sink) { generate_traffic(to, sink); }});
    PortfolioOptions po;  // three assets: about 10^7 entries, like the other rungs
    po.persistence = {1, 2, 4}, po.levels = 4, po.regimes = 6, po.drawdown = 40;
    rungs.push_back({"portfolio 3 assets c=(1,2,4)", [po] { return portfolio_size(po); },
                     [po](ModelSink& sink) { generate_portfolio(po, sink); }});
  }
  fmt::print("scale ladder: AP-PI at tolerance 1e-3 (gamma 0.9 for the random rungs), {} thread(s)\n",
             o.threads);
  fmt::print("{:<28} {:>9} {:>10} {:>11} | {:>6} {:>8} {:>6} | {:>6} {:>8} {:>8} {:>5} | {:>7} {:>5} {:>6} {:>8} {:>8} {:>13} | {:>6} {:>6} {:>5}\n",
             "rung", "states", "pairs", "entries", "gen s", "gen MiB", "MiB", "load s", "model", "load", "ratio",
             "solve s", "iters", "sweeps", "M/s/core", "solveMiB", "elim entr/cand", "g1 M/s", "gN M/s", "of gN");
  for (const Rung& rung : rungs) run_rung(rung, o);
  return 0;
}

}  // namespace apsolve::bench
