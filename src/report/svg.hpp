// The report's drawing primitives: inline SVG charts written as text, deterministic (numbers
// printed with fixed precision, no randomness, no clock), styled by the page's CSS classes.
#pragma once
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace apsolve::report_detail {

std::string esc(std::string_view text);  // HTML text and attribute escaping
std::string num(double v);               // a value as the page prints it (%.6g)
std::string coord(double v);             // an SVG coordinate (one decimal)
std::string shorten(std::string_view text, std::size_t max_chars);  // "…" past max_chars

struct Series {
  std::string name, css;  // css: the class of its line and marks (s0, s1, ...)
  std::vector<std::pair<double, double>> points;
  bool line = true;
  std::vector<std::string> labels;  // one per point, drawn beside it ("" or missing: none)
  Series(std::string name_, std::string css_, std::vector<std::pair<double, double>> points_ = {},
         bool line_ = true, std::vector<std::string> labels_ = {})
      : name(std::move(name_)), css(std::move(css_)), points(std::move(points_)), line(line_),
        labels(std::move(labels_)) {}
};
struct HLine {
  double y;
  std::string label;
};
struct VLine {
  double x;
  std::string label, css;  // css: its colour class (s0, s1, ...)
};
struct PlotSpec {
  std::string title, x_label, y_label;  // y_label "": a strip chart, no y scale drawn
  bool log_x = false, log_y = false;
  std::vector<HLine> hlines;
  std::vector<VLine> vlines;  // labelled; the x axis widens to show them
};
// A line/scatter plot; points that a log axis cannot show (<= 0, not finite) are left out
// and counted in a note. Each point is a <circle class="mark"> with a <title> tooltip.
std::string plot(const std::vector<Series>& series, const PlotSpec& spec);

// Columns [low, high) of the given heights from 0, on linear axes (a histogram).
struct Column {
  double low, high, height;
};
std::string histogram(const std::vector<Column>& columns, const PlotSpec& spec, const std::string& css = "s0");

struct Bar {
  std::string label;
  double value;
  std::string note;  // drawn after the bar ("" : the value)
};
// Horizontal bars from 0 (negative values drawn to the left of the axis).
std::string bar_chart(const std::vector<Bar>& bars, const std::string& title, const std::string& css = "s0");

// At most `max` of `n` indices, evenly spaced, the first and the last always among them.
std::vector<std::uint64_t> thin(std::uint64_t n, std::uint64_t max);

}  // namespace apsolve::report_detail
