// apcomplexity's outputs: one CSV per axis (methods) plus one of kernels, the least-squares
// growth exponents, and log-log PNG plots drawn by gnuplot (spawned without a shell).
#pragma once
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "apsolve/solvers.hpp"
#include "measure.hpp"

namespace apsolve::complexity {

// One model of one sweep and everything measured on it.
struct PointRecord {
  std::string axis, label;  // label: what was generated, e.g. "sizes=2,3 c=1,2 succ=4"
  double x = 0;             // the swept value: |S|, |A|, L or successors per pair
  std::uint32_t states = 0, actions = 0, period = 0, successors = 0;
  std::uint64_t pairs = 0, entries = 0;
  double model_mib = 0;
  KernelRow kernel;
  std::vector<MethodRow> rows;  // method_names() order
};

struct Axis {
  std::string name, x_label;  // x_label: what x is, for plot and table
  std::vector<PointRecord> points;
};

// A fitted growth exponent: slope of log(time) against log(x), and against log(entries solved).
struct Fit {
  std::string axis, series;  // series: a method (total time) or "kernel:<what>"
  int points = 0;
  double slope = NAN, r2 = NAN, slope_entries = NAN;
  double per_l_growth = NAN;  // period axis only: exp(slope of ln time against L)
  bool required = false;      // the run fails when a required fit has fewer than 2 points
  bool failed = false;
  std::string note;
};

// The default solve against the best explicit --evaluation at one point (issue 15: at most 1.5).
struct AutoRatio {
  std::string axis, label;
  double x = 0;
  std::string choice, reason;  // what `automatic` ran, and choose_evaluation's reason
  std::string best;            // the fastest explicit ap-pi/<evaluation>
  double auto_s = NAN, best_s = NAN, ratio = NAN;  // medians of the repeats
  // The same from the fastest repeat of each series: on a shared machine the median still
  // carries other jobs' time slices, the fastest run far less.
  std::string best_fastest;
  double auto_fastest_s = NAN, best_fastest_s = NAN, ratio_fastest = NAN;
  // The explicit series auto resolves to (the same code) over the best, fastest repeats: the
  // choice's cost alone, without the noise between two runs of one method.
  double ratio_choice = NAN;
};
// nullopt when ap-pi/auto or every explicit AP-PI series was skipped at this point.
std::optional<AutoRatio> auto_ratio(const PointRecord& p, const EvaluationChoice& choice);
void write_auto_ratios(const std::filesystem::path& dir, const std::vector<AutoRatio>& ratios);
std::string auto_ratio_summary(const std::vector<AutoRatio>& ratios);

void write_axis_csv(const std::filesystem::path& dir, const Axis& axis);
std::vector<Fit> fit_axis(const Axis& axis);
std::string fit_table(const std::vector<Fit>& fits);
void write_fits(const std::filesystem::path& dir, const std::vector<Fit>& fits);
// Writes <axis>-time.png, <axis>-memory.png, <axis>-kernels.png (and their .gp scripts);
// throws std::runtime_error when gnuplot cannot be started or fails.
std::vector<std::filesystem::path> plot_axis(const std::filesystem::path& dir, const Axis& axis);

}  // namespace apsolve::complexity
