#include "report.hpp"

#include <spawn.h>
#include <unistd.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <iterator>
#include <stdexcept>
#include <tuple>

#include <fmt/format.h>

#include "apsolve/format.hpp"

extern char** environ;

namespace apsolve::complexity {

namespace fs = std::filesystem;

namespace {

std::string num(double v) { return std::isfinite(v) ? fmt::format("{:.6g}", v) : ""; }

std::string quoted(const std::string& s) {  // RFC 4180
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string point_columns(const PointRecord& p) {
  return fmt::format("{},{},{},{},{},{},{},{},{}", p.axis, num(p.x), quoted(p.label), p.states, p.actions,
                     p.period, p.successors, p.pairs, p.entries);
}
const char* kPointHeader = "axis,x,label,states,actions,period,successors,pairs,entries";

struct Sample { double x, y, entries; };

// Least-squares slope and r^2 of y on x; NaN when fewer than 2 points or x does not vary.
std::pair<double, double> least_squares(const std::vector<std::pair<double, double>>& xy) {
  const double n = double(xy.size());
  if (xy.size() < 2) return {NAN, NAN};
  double sx = 0, sy = 0, lo = xy[0].first, hi = lo;
  for (auto [x, y] : xy) sx += x, sy += y, lo = std::min(lo, x), hi = std::max(hi, x);
  if (hi - lo <= 1e-9 * std::max(1.0, std::abs(hi))) return {NAN, NAN};  // x constant: no slope
  const double mx = sx / n, my = sy / n;
  double sxx = 0, sxy = 0, syy = 0;
  for (auto [x, y] : xy) sxx += (x - mx) * (x - mx), sxy += (x - mx) * (y - my), syy += (y - my) * (y - my);
  if (sxx <= 0) return {NAN, NAN};
  const double slope = sxy / sxx;
  return {slope, syy > 0 ? sxy * sxy / (sxx * syy) : 1.0};
}

Fit fit_samples(const Axis& axis, const std::string& series, const std::vector<Sample>& s, bool required) {
  Fit f;
  f.axis = axis.name, f.series = series, f.required = required;
  std::vector<std::pair<double, double>> lx, le, lin;
  for (const Sample& p : s) {
    if (!(p.y > 0) || !(p.x > 0)) continue;  // timings below the clock's resolution cannot be logged
    lx.emplace_back(std::log(p.x), std::log(p.y));
    if (p.entries > 0) le.emplace_back(std::log(p.entries), std::log(p.y));
    lin.emplace_back(p.x, std::log(p.y));
  }
  f.points = int(lx.size());
  std::tie(f.slope, f.r2) = least_squares(lx);
  f.slope_entries = least_squares(le).first;
  if (axis.name == "period") f.per_l_growth = std::exp(least_squares(lin).first);
  if (f.points < 2) {
    f.note = fmt::format("only {} measured point(s)", f.points);
    f.failed = required;
  } else if (!std::isfinite(f.slope)) {
    f.note = "fit failed";
    f.failed = true;
  }
  return f;
}

// Runs `gnuplot script` and waits; no shell, so no quoting of the path is needed.
void run_gnuplot(const fs::path& script) {
  std::vector<std::string> args{"gnuplot", script.string()};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid;
  if (const int rc = posix_spawnp(&pid, "gnuplot", nullptr, nullptr, argv.data(), environ); rc != 0)
    throw std::runtime_error(fmt::format("cannot start gnuplot for {} ({}); install gnuplot-nox "
                                         "(tools/setup.sh does)", script.string(), std::strerror(rc)));
  int status = 0;
  if (waitpid(pid, &status, 0) < 0 || !WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw std::runtime_error(fmt::format("gnuplot failed on {}", script.string()));
}

std::string gp_string(const std::string& s) {  // gnuplot single quotes: '' is a quote
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

struct Series { std::string title; std::vector<std::pair<double, double>> xy; };

// Eight colours that stay distinct on white (gnuplot's default 5th, yellow, does not).
const char* kPalette =
    "set linetype 1 lc rgb '#1f77b4' lw 2 pt 7\nset linetype 2 lc rgb '#d62728' lw 2 pt 5\n"
    "set linetype 3 lc rgb '#2ca02c' lw 2 pt 9\nset linetype 4 lc rgb '#9467bd' lw 2 pt 11\n"
    "set linetype 5 lc rgb '#ff7f0e' lw 2 pt 13\nset linetype 6 lc rgb '#8c564b' lw 2 pt 6\n"
    "set linetype 7 lc rgb '#e377c2' lw 2 pt 4\nset linetype 8 lc rgb '#000000' lw 2 pt 8\n";

// One log-log plot from inline data blocks; the PNG is renamed into place once gnuplot succeeds.
fs::path plot(const fs::path& dir, const std::string& name, const std::string& title, const std::string& xlabel,
              const std::string& ylabel, const std::vector<Series>& series) {
  // gnuplot writes a temporary named like OutputFile's; its bytes then go through OutputFile.
  const fs::path png = dir / (name + ".png"), gp = dir / (name + ".gp"),
                 tmp = dir / fmt::format(".{}.png{}{}.gnuplot", name, kTempMarker, ::getpid());
  std::string script = fmt::format(
      "set terminal pngcairo size 960,640 noenhanced font ',10'\nset output {}\nset logscale xy\n"
      "set grid\nset key top left box opaque\nset title {}\nset xlabel {}\nset ylabel {}\n{}",
      gp_string(tmp.string()), gp_string(title), gp_string(xlabel), gp_string(ylabel), kPalette);
  std::string plots;
  int block = 0;
  for (const Series& s : series) {
    if (s.xy.empty()) continue;
    script += fmt::format("$d{} << EOD\n", block);
    for (auto [x, y] : s.xy) script += fmt::format("{:.9g} {:.9g}\n", x, y);
    script += "EOD\n";
    plots += fmt::format("{}$d{} using 1:2 with linespoints pointsize 1.2 title {}", plots.empty() ? "" : ", ",
                         block++, gp_string(s.title));
  }
  if (plots.empty()) throw std::runtime_error(fmt::format("{}: no measured point to plot", name));
  write_file_atomic(gp, script + "plot " + plots + "\nunset output\n");
  struct Remove {
    fs::path p;
    ~Remove() { std::error_code ec; fs::remove(p, ec); }
  } remove_tmp{tmp};
  run_gnuplot(gp);
  std::ifstream in(tmp, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), {});
  if (!in.good() && !in.eof()) throw std::runtime_error(fmt::format("cannot read gnuplot's output {}", tmp.string()));
  write_file_atomic(png, bytes);
  return png;
}

}  // namespace

std::optional<AutoRatio> auto_ratio(const PointRecord& p, const EvaluationChoice& choice) {
  AutoRatio a;
  a.axis = p.axis, a.label = p.label, a.x = p.x;
  a.choice = to_string(choice.method), a.reason = choice.reason;
  for (const MethodRow& r : p.rows) {
    if (r.status != "ok" || r.method.rfind("ap-pi/", 0) != 0) continue;
    if (r.method == "ap-pi/auto") {
      a.auto_s = r.total_s, a.auto_fastest_s = r.fastest_s;
      continue;
    }
    if (!(r.total_s >= a.best_s)) a.best_s = r.total_s, a.best = r.method;
    if (!(r.fastest_s >= a.best_fastest_s)) a.best_fastest_s = r.fastest_s, a.best_fastest = r.method;
  }
  if (!std::isfinite(a.auto_s) || !std::isfinite(a.best_s)) return std::nullopt;
  a.ratio = a.auto_s / a.best_s;
  a.ratio_fastest = a.auto_fastest_s / a.best_fastest_s;
  for (const MethodRow& r : p.rows)
    if (r.status == "ok" && r.method == "ap-pi/" + a.choice) a.ratio_choice = r.fastest_s / a.best_fastest_s;
  return a;
}

void write_auto_ratios(const fs::path& dir, const std::vector<AutoRatio>& ratios) {
  std::string csv = "axis,x,label,auto_choice,auto_s,best_explicit,best_s,ratio,auto_fastest_s,best_explicit_fastest,"
                    "best_fastest_s,ratio_fastest,ratio_choice,reason\n";
  for (const AutoRatio& a : ratios)
    csv += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", a.axis, num(a.x), quoted(a.label), a.choice,
                       num(a.auto_s), a.best, num(a.best_s), num(a.ratio), num(a.auto_fastest_s), a.best_fastest,
                       num(a.best_fastest_s), num(a.ratio_fastest), num(a.ratio_choice), quoted(a.reason));
  write_file_atomic(dir / "auto.csv", csv);
}

std::string auto_ratio_summary(const std::vector<AutoRatio>& ratios) {
  std::string out = fmt::format("auto against the best explicit --evaluation (medians; fastest repeats; "
                                "'choice': the explicit series auto resolves to, fastest repeats)\n"
                                "{:<11} {:>6} {:>7} {:>10} {:>7} {:>10} {:>6}   {:>10} {:>7} {:>10} {:>6}  {:>6}\n", "axis", "x",
                                "auto", "auto s", "best", "best s", "ratio", "auto s", "best", "best s", "ratio", "choice");
  int over = 0, over_fastest = 0, over_choice = 0;
  double worst = 0, worst_fastest = 0, worst_choice = 0;
  for (const AutoRatio& a : ratios) {
    out += fmt::format("{:<11} {:>6g} {:>7} {:>10.4f} {:>7} {:>10.4f} {:>6.2f}   {:>10.4f} {:>7} {:>10.4f} {:>6.2f}  {:>6.2f}{}\n",
                       a.axis, a.x, a.choice, a.auto_s, a.best.substr(6), a.best_s, a.ratio, a.auto_fastest_s,
                       a.best_fastest.substr(6), a.best_fastest_s, a.ratio_fastest, a.ratio_choice,
                       a.ratio > 1.5 || a.ratio_fastest > 1.5 || a.ratio_choice > 1.5 ? "  over 1.5" : "");
    over += a.ratio > 1.5, worst = std::max(worst, a.ratio);
    over_fastest += a.ratio_fastest > 1.5, worst_fastest = std::max(worst_fastest, a.ratio_fastest);
    over_choice += a.ratio_choice > 1.5, worst_choice = std::max(worst_choice, a.ratio_choice);
  }
  return out + fmt::format("auto/best over 1.5 at {} of {} points (medians; worst {:.2f}), at {} (fastest repeats; worst "
                           "{:.2f}); the choice's series over 1.5 at {} (worst {:.2f})\n",
                           over, ratios.size(), worst, over_fastest, worst_fastest, over_choice, worst_choice);
}

void write_axis_csv(const fs::path& dir, const Axis& axis) {
  std::string m = fmt::format("{},method,status,reason,repeats,total_s,per_sweep_s,per_improvement_s,"
                              "per_iteration_s,iterations,sweeps,solved_states,solved_rows,solved_entries,"
                              "macro_actions,peak_mib,model_mib,objective,bound\n", kPointHeader);
  std::string k = fmt::format("{},model_mib,table_rows,cycle_entries,eval_cycle_s,backup_phase_s,backup_entries_per_s,backup_gbps,"
                              "triad_fraction,improve_factored_s,improve_plain_s,plain_over_factored,"
                              "plain_reason,plain_differences\n", kPointHeader);
  for (const PointRecord& p : axis.points) {
    for (const MethodRow& r : p.rows)
      m += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", point_columns(p), r.method,
                       r.status, quoted(r.reason), r.repeats, num(r.total_s), num(r.per_sweep_s),
                       num(r.per_improvement_s), num(r.per_iteration_s), r.iterations, r.sweeps,
                       r.solved_states, r.solved_rows, r.solved_entries, r.macro_actions, num(r.peak_mib),
                       num(p.model_mib), num(r.objective), num(r.bound));
    const KernelRow& q = p.kernel;
    k += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", point_columns(p), num(p.model_mib),
                     q.table_rows, q.cycle_entries, num(q.cycle_s),
                     num(q.backup_phase_s), num(q.backup_entries_per_s), num(q.backup_gbps),
                     num(q.triad_fraction), num(q.improve_s), num(q.improve_plain_s),
                     num(q.improve_plain_s / q.improve_s), quoted(q.plain_reason), q.plain_differences);
  }
  write_file_atomic(dir / (axis.name + ".csv"), m);
  write_file_atomic(dir / (axis.name + "-kernels.csv"), k);
}

std::vector<Fit> fit_axis(const Axis& axis) {
  std::vector<Fit> fits;
  const bool actions_axis = axis.name == "factors" || axis.name == "sizes";
  for (std::size_t i = 0; i < method_names().size(); ++i) {
    const std::string& name = method_names()[i];
    std::vector<Sample> s;
    for (const PointRecord& p : axis.points)
      if (p.rows[i].status == "ok") s.push_back({p.x, p.rows[i].total_s, double(p.rows[i].solved_entries)});
    const bool selected = std::any_of(axis.points.begin(), axis.points.end(), [&](const PointRecord& p) {
      return p.rows[i].reason != "not selected (--methods)";
    });
    const bool required = selected && (name == "ap-pi/sweeps" ||
                                       (axis.name == "period" && (name == "exhaustive" || name == "augmented-history")));
    fits.push_back(fit_samples(axis, name, s, required));
  }
  // "vs entries" for a kernel: the transition entries that one call reads.
  using Reads = double (*)(const PointRecord&);
  auto kernel = [&](const std::string& what, double KernelRow::*field, bool required, Reads reads) {
    std::vector<Sample> s;
    for (const PointRecord& p : axis.points) s.push_back({p.x, p.kernel.*field, reads(p)});
    fits.push_back(fit_samples(axis, "kernel:" + what, s, required));
  };
  const Reads cycle = [](const PointRecord& p) { return double(p.kernel.cycle_entries); };
  const Reads phase = [](const PointRecord& p) { return double(p.entries); };
  const Reads all_phases = [](const PointRecord& p) { return double(p.entries) * p.period; };
  kernel("eval-cycle", &KernelRow::cycle_s, true, cycle);
  kernel("backup-phase", &KernelRow::backup_phase_s, false, phase);
  kernel("improve-factored", &KernelRow::improve_s, actions_axis, all_phases);
  kernel("improve-plain", &KernelRow::improve_plain_s, actions_axis, all_phases);
  return fits;
}

std::string fit_table(const std::vector<Fit>& fits) {
  std::string out = fmt::format("{:<11} {:<24} {:>6} {:>9} {:>6} {:>11} {:>10}  {}\n", "axis", "series", "points",
                                "exponent", "r2", "vs entries", "per-L x", "note");
  for (const Fit& f : fits)
    out += fmt::format("{:<11} {:<24} {:>6} {:>9} {:>6} {:>11} {:>10}  {}{}\n", f.axis, f.series, f.points,
                       std::isfinite(f.slope) ? fmt::format("{:.2f}", f.slope) : "-",
                       std::isfinite(f.r2) ? fmt::format("{:.2f}", f.r2) : "-",
                       std::isfinite(f.slope_entries) ? fmt::format("{:.2f}", f.slope_entries) : "-",
                       std::isfinite(f.per_l_growth) ? fmt::format("{:.3f}", f.per_l_growth) : "-", f.note,
                       f.failed ? " (FAILED: required)" : "");
  return out;
}

void write_fits(const fs::path& dir, const std::vector<Fit>& fits) {
  std::string csv = "axis,series,points,exponent,r2,exponent_vs_entries,per_L_growth,required,failed,note\n";
  for (const Fit& f : fits)
    csv += fmt::format("{},{},{},{},{},{},{},{},{},{}\n", f.axis, f.series, f.points, num(f.slope), num(f.r2),
                       num(f.slope_entries), num(f.per_l_growth), int(f.required), int(f.failed), quoted(f.note));
  write_file_atomic(dir / "exponents.csv", csv);
  write_file_atomic(dir / "exponents.txt", fit_table(fits));
}

std::vector<fs::path> plot_axis(const fs::path& dir, const Axis& axis) {
  std::vector<Series> time, memory;
  for (std::size_t i = 0; i < method_names().size(); ++i) {
    Series t{method_names()[i], {}}, m{method_names()[i], {}};
    for (const PointRecord& p : axis.points) {
      const MethodRow& r = p.rows[i];
      if (r.status != "ok") continue;
      if (r.total_s > 0) t.xy.emplace_back(p.x, r.total_s);
      if (r.peak_mib > 0) m.xy.emplace_back(p.x, r.peak_mib);
    }
    time.push_back(t), memory.push_back(m);
  }
  std::vector<Series> kernels;
  auto add = [&](const std::string& title, const std::function<double(const PointRecord&)>& y) {
    Series s{title, {}};
    for (const PointRecord& p : axis.points)
      if (const double v = y(p); v > 0) s.xy.emplace_back(p.x, v);
    kernels.push_back(s);
  };
  add("evaluation L-cycle", [](const PointRecord& p) { return p.kernel.cycle_s; });
  add("optimality backup, one phase", [](const PointRecord& p) { return p.kernel.backup_phase_s; });
  add("improvement, factored (all phases)", [](const PointRecord& p) { return p.kernel.improve_s; });
  add("improvement, plain (all phases)", [](const PointRecord& p) { return p.kernel.improve_plain_s; });
  const std::string x = axis.x_label;
  return {plot(dir, axis.name + "-time", axis.name + ": time to the tolerance (median; skipped points absent)", x,
               "seconds", time),
          plot(dir, axis.name + "-memory", axis.name + ": peak resident memory of the run (model included)", x,
               "MiB", memory),
          plot(dir, axis.name + "-kernels", axis.name + ": AP-PI kernels, single thread", x, "seconds", kernels)};
}

}  // namespace apsolve::complexity
