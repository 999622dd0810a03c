// apcomplexity's outputs: one CSV per axis (methods) plus one of kernels, the least-squares
// growth exponents, and log-log PNG plots drawn by gnuplot (spawned without a shell).
#pragma once
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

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

void write_axis_csv(const std::filesystem::path& dir, const Axis& axis);
std::vector<Fit> fit_axis(const Axis& axis);
std::string fit_table(const std::vector<Fit>& fits);
void write_fits(const std::filesystem::path& dir, const std::vector<Fit>& fits);
// Writes <axis>-time.png, <axis>-memory.png, <axis>-kernels.png (and their .gp scripts);
// throws std::runtime_error when gnuplot cannot be started or fails.
std::vector<std::filesystem::path> plot_axis(const std::filesystem::path& dir, const Axis& axis);

}  // namespace apsolve::complexity
