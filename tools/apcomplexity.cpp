// apcomplexity: how the cost of AP-PI and of every Section-3 baseline grows on this machine.
// Sweeps five axes of seeded random models (apgen random), changing only the swept quantity:
//   states      |S|
//   factors     number of binary factors (|A| = 2^K)
//   sizes       values per factor of two factors (|A| = n^2)
//   period      L through persistence vectors (1) ... (4,6,10), padded with c = 1 factors
//   successors  transition entries per (s,a) pair
// For each point and method it records total time to a fixed certified tolerance (median of
// repeats), time per sweep and per improvement, iterations, peak memory and the size solved;
// per point, the AP-PI kernels (evaluation cycle, optimality backup against a triad measured
// in the same run, improvement factored and plain). Output: <axis>.csv, <axis>-kernels.csv,
// log-log PNGs via gnuplot, exponents.{csv,txt} and run.txt. Exit 1 if a required fit failed.
#include <omp.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <numeric>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "apcomplexity/measure.hpp"
#include "apcomplexity/report.hpp"
#include "apsolve/errors.hpp"
#include "apsolve/format.hpp"
#include "apsolve/generators.hpp"
#include "apsolve/limits.hpp"
#include "cli/common.hpp"

using namespace apsolve;
using namespace apsolve::complexity;
namespace fs = std::filesystem;

namespace {

struct Plan {
  Axis axis;
  std::vector<RandomOptions> models;  // one per point
};

std::string join(const std::vector<std::uint32_t>& v) {
  std::string s;
  for (std::uint32_t x : v) s += (s.empty() ? "" : ",") + std::to_string(x);
  return s;
}

RandomOptions base_model(std::uint32_t states, std::vector<std::uint32_t> sizes, std::vector<std::uint32_t> c,
                         std::uint32_t successors, std::uint64_t seed) {
  RandomOptions o;
  o.states = states, o.sizes = std::move(sizes), o.persistence = std::move(c);
  o.successors = successors, o.seed = seed;
  return o;
}

std::vector<Plan> make_plans(bool quick, std::uint64_t seed) {
  std::vector<Plan> plans;
  auto add = [&](const std::string& name, const std::string& x_label) -> Plan& {
    plans.push_back({{name, x_label, {}}, {}});
    return plans.back();
  };
  auto point = [](Plan& p, double x, RandomOptions o) {
    PointRecord r;
    r.axis = p.axis.name, r.x = x;
    r.label = fmt::format("S={} sizes={} c={} succ={}", o.states, join(o.sizes), join(o.persistence), o.successors);
    p.axis.points.push_back(r);
    p.models.push_back(std::move(o));
  };
  {  // |S|; |A| = 6, L = 2
    Plan& p = add("states", "states |S|");
    const std::vector<std::uint32_t> S = quick ? std::vector<std::uint32_t>{40, 80, 160, 320}
                                               : std::vector<std::uint32_t>{500, 1000, 2000, 4000, 8000, 16000, 32000, 64000};
    for (std::uint32_t s : S) point(p, s, base_model(s, {2, 3}, {1, 2}, quick ? 3 : 4, seed));
  }
  {  // K binary factors, c = (2,1,2,1,...) so L = 2 throughout
    Plan& p = add("factors", "joint actions |A| = 2^K (K binary factors)");
    for (std::uint32_t K = 1; K <= (quick ? 4u : 8u); ++K) {
      std::vector<std::uint32_t> sizes(K, 2), c(K);
      for (std::uint32_t k = 0; k < K; ++k) c[k] = k % 2 ? 1 : 2;
      point(p, std::pow(2.0, K), base_model(quick ? 30 : 1000, sizes, c, quick ? 3 : 4, seed));
    }
  }
  {  // two factors of n values, c = (2,1)
    Plan& p = add("sizes", "joint actions |A| = n^2 (two factors of n values)");
    const std::vector<std::uint32_t> N = quick ? std::vector<std::uint32_t>{2, 3, 4, 6}
                                               : std::vector<std::uint32_t>{2, 3, 4, 6, 8, 12, 16, 24, 32};
    for (std::uint32_t n : N) point(p, double(n) * n, base_model(quick ? 30 : 1000, {n, n}, {2, 1}, quick ? 3 : 4, seed));
  }
  {  // L through the persistence vectors, always three binary factors (padding with c = 1)
    Plan& p = add("period", "period L = lcm(c)");
    const std::vector<std::vector<std::uint32_t>> C{{1, 1, 1}, {2, 1, 1}, {4, 2, 1}, {2, 3, 1}, {2, 3, 5}, {4, 6, 10}};
    for (const auto& c : C) {
      const std::uint32_t L = std::accumulate(c.begin(), c.end(), 1u, [](std::uint32_t a, std::uint32_t b) { return std::lcm(a, b); });
      point(p, L, base_model(quick ? 12 : 1000, {2, 2, 2}, c, quick ? 2 : 4, seed));
    }
  }
  {  // successors per pair; |A| = 6, L = 2
    Plan& p = add("successors", "successors per (s,a) pair");
    const std::vector<std::uint32_t> K = quick ? std::vector<std::uint32_t>{1, 2, 4, 8}
                                               : std::vector<std::uint32_t>{1, 2, 4, 8, 16, 32, 64, 128};
    for (std::uint32_t k : K) point(p, k, base_model(quick ? 60 : 2000, {2, 3}, {1, 2}, k, seed));
  }
  return plans;
}

// Skips a run whose time the previous points of the same method on this axis predict to be
// over the cap (power law through the last two points, exponent at least 1), and every point
// after one that hit the cap. Returns the reason, or "" to run it.
struct Trend {
  std::vector<std::pair<double, double>> ok;  // (x, seconds)
  std::string capped;                         // set once a point hit the cap
};

std::string predict_skip(const Trend& tr, double x, double cap) {
  if (!tr.capped.empty()) return tr.capped;
  if (tr.ok.empty()) return "";
  const auto [x1, t1] = tr.ok.back();
  double slope = 1;
  if (tr.ok.size() >= 2) {
    const auto [x0, t0] = tr.ok[tr.ok.size() - 2];
    if (x1 > x0 && t0 > 0 && t1 > 0) slope = std::clamp(std::log(t1 / t0) / std::log(x1 / x0), 1.0, 8.0);
  }
  const double predicted = t1 * std::pow(x / x1, slope);
  if (predicted <= cap) return "";
  return fmt::format("time cap: predicted {:.3g} s from the previous points (exponent {:.2f}) > cap {:g} s",
                     predicted, slope, cap);
}

std::string load_average() {
  std::ifstream f("/proc/loadavg");
  std::string a, b, c;
  return f >> a >> b >> c ? fmt::format("{} {} {}", a, b, c) : std::string("unavailable");
}

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  char buf[64];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S UTC", std::gmtime(&t));
  return buf;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"apsolve complexity benchmarks: scaling in |S|, |A|, L and successors for AP-PI and "
               "every baseline, with CSV, log-log plots and fitted exponents", "apcomplexity"};
  std::string out_dir, budget_text;
  bool quick = false;
  RunConfig cfg;
  cfg.cap_seconds = 60;
  std::uint64_t seed = 1;
  std::vector<std::string> only, methods;
  app.add_option("--out", out_dir, "directory for the CSV files, plots and exponent table")->required();
  app.add_flag("--quick", quick, "tiny sizes, one repetition, 5 s cap (seconds in all; for CI)");
  app.add_option("--repeat", cfg.repeat, "runs per measurement, median reported (default 3; --quick 1)")->check(CLI::PositiveNumber);
  app.add_option("--cap", cfg.cap_seconds, "time cap per run in seconds (default 60; --quick 5)")->check(CLI::PositiveNumber);
  app.add_option("--budget", budget_text, "memory a method may build, e.g. 4G (default 4G; --quick 256M)");
  app.add_option("--tolerance", cfg.tolerance, "certified bound every method solves to")->check(CLI::PositiveNumber);
  app.add_option("--seed", seed, "seed of the random models");
  app.add_option("--axes", only, "only these axes, comma-separated")
      ->delimiter(',')
      ->check(CLI::IsMember({"states", "factors", "sizes", "period", "successors"}));
  app.add_option("--methods", methods, "only these methods, comma-separated (the others are listed as skipped)")
      ->delimiter(',')
      ->check(CLI::IsMember(complexity::method_names()));
  CLI11_PARSE_OR_USAGE(app, argc, argv);
  return cli::guarded_main([&] {
    // One thread everywhere, including the parts that take the OpenMP default (the baselines'
    // final evaluation, Eigen's sparse products): comparable numbers, and no spinning threads
    // fighting for a loaded machine's cores.
    omp_set_num_threads(1);
    if (quick) {
      if (app.count("--repeat") == 0) cfg.repeat = 1;
      if (app.count("--cap") == 0) cfg.cap_seconds = 5;
      cfg.plain_max_ops = 1e8;
    }
    cfg.repeat_below = cfg.cap_seconds / 10;
    cfg.budget = budget_text.empty() ? (quick ? 256ull << 20 : 4ull << 30) : cli::parse_bytes(budget_text, "--budget");
    std::vector<Plan> plans = make_plans(quick, seed);
    if (!only.empty())
      std::erase_if(plans, [&](const Plan& p) { return std::find(only.begin(), only.end(), p.axis.name) == only.end(); });
    const fs::path dir(out_dir);
    fs::create_directories(dir);

    const auto t_start = std::chrono::steady_clock::now();
    const std::string started = utc_now(), load_start = load_average();
    const std::uint64_t triad_n = quick ? 1u << 21 : 1u << 25;
    const double triad_start = triad_gbps(triad_n, 5);
    fmt::print("apcomplexity {}: tolerance {:g}, {} repeat(s), cap {:g} s, budget {}, seed {}\n", quick ? "--quick" : "full",
               cfg.tolerance, cfg.repeat, cfg.cap_seconds, format_bytes(cfg.budget), seed);
    fmt::print("triad     {:.2f} GB/s single-threaded ({} doubles per array); load average {}\n\n", triad_start,
               triad_n, load_start);

    std::vector<Fit> fits;
    std::vector<fs::path> pngs;
    std::vector<AutoRatio> ratios;
    for (Plan& plan : plans) {
      std::map<std::string, Trend> trend;
      for (std::size_t i = 0; i < plan.models.size(); ++i) {
        PointRecord& p = plan.axis.points[i];
        RandomOptions mo = plan.models[i];
        mo.memory_limit = cfg.budget;
        const Model model = make_random(mo);
        p.states = model.num_states(), p.actions = model.num_actions(), p.period = model.period();
        p.successors = mo.successors, p.pairs = model.transitions.num_rows(), p.entries = model.transitions.nnz();
        p.model_mib = double(model.bytes()) / 1048576.0;
        p.kernel = run_kernels(model, cfg, triad_start);
        fmt::print("{:<10} x={:<6g} {}: cycle {:.3g} s, backup {:.0f}% of triad, improvement {:.3g} s factored, {} plain\n",
                   plan.axis.name, p.x, p.label, p.kernel.cycle_s, 100 * p.kernel.triad_fraction, p.kernel.improve_s,
                   std::isfinite(p.kernel.improve_plain_s) ? fmt::format("{:.3g} s", p.kernel.improve_plain_s)
                                                           : "skipped (" + p.kernel.plain_reason + ")");
        for (const std::string& method : complexity::method_names()) {
          Trend& tr = trend[method];
          MethodRow row;
          std::string why = refused_by_budget(method, model, cfg) ? "" : predict_skip(tr, p.x, cfg.cap_seconds);
          if (!methods.empty() && std::find(methods.begin(), methods.end(), method) == methods.end())
            why = "not selected (--methods)";
          if (!why.empty()) {
            row.method = method, row.status = "skipped", row.reason = why;
          } else {
            row = run_method(method, model, cfg);
          }
          if (row.status == "ok") tr.ok.emplace_back(p.x, row.total_s);
          if (row.status == "skipped" && row.reason.rfind("time cap", 0) == 0 && tr.capped.empty())
            tr.capped = fmt::format("time cap: skipped since x={:g}, where the run was {}", p.x,
                                    why.empty() ? "stopped at the cap" : "predicted over the cap");
          fmt::print("  {:<18} {}\n", method,
                     row.status == "skipped" ? "skipped: " + row.reason
                                             : fmt::format("{:>9.4f} s  {:>5} it  {:>7} sweeps  {:>9} entries  {:>7.1f} MiB{}",
                                                           row.total_s, row.iterations, row.sweeps, row.solved_entries,
                                                           row.peak_mib, row.status == "ok" ? "" : "  NOT CONVERGED"));
          p.rows.push_back(row);
        }
        if (const auto r = auto_ratio(p, choose_evaluation(model, cfg.budget)); r) {
          fmt::print("  auto/best          {:.2f} (fastest repeats: {:.2f}; auto ran {}, best explicit {}: {:.4f} s)\n",
                     r->ratio, r->ratio_fastest, r->choice, r->best, r->best_s);
          ratios.push_back(*r);
        }
        std::fflush(stdout);
        write_axis_csv(dir, plan.axis);  // after every point, so a long run leaves partial results
      }
      const std::vector<Fit> f = fit_axis(plan.axis);
      fits.insert(fits.end(), f.begin(), f.end());
      const auto made = plot_axis(dir, plan.axis);
      pngs.insert(pngs.end(), made.begin(), made.end());
      fmt::print("\n");
    }
    write_fits(dir, fits);
    if (!ratios.empty()) {
      write_auto_ratios(dir, ratios);
      fmt::print("{}\n", auto_ratio_summary(ratios));
    }

    const double triad_end = triad_gbps(triad_n, 5);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
    std::string command = "apcomplexity";
    for (int i = 1; i < argc; ++i) command += std::string(" ") + argv[i];
    write_file_atomic(dir / "run.txt",
                      fmt::format("command        {}\nstarted        {}\nwall time      {:.0f} s\n"
                                  "load average   {} at the start, {} at the end\n"
                                  "triad          {:.2f} GB/s at the start, {:.2f} GB/s at the end (single thread, "
                                  "24 bytes per element, {} doubles per array)\n"
                                  "settings       tolerance {:g}, {} repeat(s) (runs over {:g} s not repeated), "
                                  "cap {:g} s per run, budget {}, seed {}, 1 thread\n",
                                  command, started, wall, load_start, load_average(), triad_start, triad_end, triad_n,
                                  cfg.tolerance, cfg.repeat, cfg.repeat_below, cfg.cap_seconds,
                                  format_bytes(cfg.budget), seed));
    fmt::print("growth exponents (slope of log time against log x; 'vs entries': against the entries "
               "actually solved; 'per-L x': time factor per unit of L)\n{}", fit_table(fits));
    fmt::print("\ntriad {:.2f} GB/s at the start, {:.2f} GB/s at the end; {:.0f} s in all; wrote {} CSV files, "
               "{} plots, exponents.csv, exponents.txt and run.txt to {}\n",
               triad_start, triad_end, wall, 2 * plans.size(), pngs.size(), dir.string());
    const auto failed = std::count_if(fits.begin(), fits.end(), [](const Fit& f) { return f.failed; });
    if (failed) fmt::print(stderr, "error: {} required growth exponent(s) could not be fitted\n", failed);
    return failed ? 1 : 0;
  });
}
