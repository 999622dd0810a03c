#include "report/svg.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

namespace apsolve::report_detail {

std::string esc(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string num(double v) {
  if (std::isnan(v)) return "NaN";
  if (std::isinf(v)) return v > 0 ? "∞" : "−∞";
  return fmt::format("{:.6g}", v);
}

std::string coord(double v) { return fmt::format("{:.1f}", v); }

std::string shorten(std::string_view text, std::size_t max_chars) {
  if (text.size() <= max_chars) return std::string(text);
  std::size_t cut = max_chars;
  while (cut > 0 && (static_cast<unsigned char>(text[cut]) & 0xC0) == 0x80) --cut;  // UTF-8 boundary
  return std::string(text.substr(0, cut)) + "…";
}

std::vector<std::uint64_t> thin(std::uint64_t n, std::uint64_t max) {
  std::vector<std::uint64_t> out;
  if (n == 0 || max == 0) return out;
  if (n <= max) {
    for (std::uint64_t i = 0; i < n; ++i) out.push_back(i);
    return out;
  }
  if (max == 1) return {n - 1};
  for (std::uint64_t k = 0; k < max; ++k) {
    const auto i = static_cast<std::uint64_t>(std::llround(static_cast<double>(k) * static_cast<double>(n - 1) /
                                                           static_cast<double>(max - 1)));
    if (out.empty() || out.back() != i) out.push_back(i);
  }
  return out;
}

namespace {

constexpr double kW = 640, kH = 320, kLeft = 78, kRight = 24, kTop = 34, kBottom = 48;

struct Axis {
  double lo = 0, hi = 1;
  bool log = false;
  double pixel0 = 0, pixel1 = 1;  // where lo and hi land
  double map(double v) const {
    const double a = log ? std::log10(lo) : lo, b = log ? std::log10(hi) : hi;
    const double x = log ? std::log10(v) : v;
    return pixel0 + (x - a) / (b - a) * (pixel1 - pixel0);
  }
  std::vector<double> ticks() const {
    std::vector<double> out;
    if (log) {
      const int a = static_cast<int>(std::floor(std::log10(lo) + 1e-9));
      const int b = static_cast<int>(std::ceil(std::log10(hi) - 1e-9));
      const int step = std::max(1, (b - a) / 8 + ((b - a) % 8 ? 1 : 0));
      for (int e = a; e <= b; e += step) out.push_back(std::pow(10.0, e));
      return out;
    }
    const double raw = (hi - lo) / 6, mag = std::pow(10.0, std::floor(std::log10(raw)));
    double step = mag;
    for (double m : {1.0, 2.0, 5.0, 10.0})
      if (raw <= m * mag) { step = m * mag; break; }
    for (double t = std::ceil(lo / step) * step; t <= hi + step * 1e-9; t += step)
      out.push_back(std::abs(t) < step * 1e-9 ? 0.0 : t);
    return out;
  }
};

bool shown(double v, bool log) { return std::isfinite(v) && (!log || v > 0); }

// The range of the values an axis shows, widened where it is empty; log axes snap to decades.
Axis make_axis(std::vector<double> v, bool log, double p0, double p1) {
  Axis ax;
  ax.log = log;
  ax.pixel0 = p0, ax.pixel1 = p1;
  std::erase_if(v, [&](double x) { return !shown(x, log); });
  if (v.empty()) v = {log ? 1.0 : 0.0};
  auto [mn, mx] = std::minmax_element(v.begin(), v.end());
  ax.lo = *mn, ax.hi = *mx;
  if (log) {
    ax.lo = std::pow(10.0, std::floor(std::log10(ax.lo)));
    ax.hi = std::pow(10.0, std::ceil(std::log10(ax.hi)));
    if (ax.hi <= ax.lo) ax.hi = ax.lo * 10;
  } else {
    const double pad = ax.hi > ax.lo ? (ax.hi - ax.lo) * 0.05 : std::max(1.0, std::abs(ax.lo) * 0.1);
    ax.lo -= pad, ax.hi += pad;
  }
  return ax;
}

std::string tick_label(double v, bool log) {
  if (log) return fmt::format("1e{}", static_cast<int>(std::lround(std::log10(v))));
  return num(v);
}

// The frame, grid, ticks, axis labels, horizontal and vertical lines of a plot.
std::string frame(const Axis& ax, const Axis& ay, const PlotSpec& spec) {
  std::string out = fmt::format(
      "<svg class=\"plot\" viewBox=\"0 0 {} {}\" width=\"{}\" height=\"{}\" role=\"img\" "
      "aria-label=\"{}\" xmlns=\"http://www.w3.org/2000/svg\">\n",
      kW, kH, kW, kH, esc(spec.title));
  out += fmt::format("<text class=\"title\" x=\"{}\" y=\"14\">{}</text>\n", coord(kLeft), esc(spec.title));
  out += fmt::format("<rect class=\"frame\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\"/>\n", coord(kLeft),
                     coord(kTop), coord(kW - kLeft - kRight), coord(kH - kTop - kBottom));
  for (double t : ax.ticks()) {
    const double px = ax.map(t);
    out += fmt::format("<line class=\"grid\" x1=\"{0}\" y1=\"{1}\" x2=\"{0}\" y2=\"{2}\"/>"
                       "<text class=\"tick\" x=\"{0}\" y=\"{3}\" text-anchor=\"middle\">{4}</text>\n",
                       coord(px), coord(kTop), coord(kH - kBottom), coord(kH - kBottom + 16), tick_label(t, ax.log));
  }
  for (double t : spec.y_label.empty() ? std::vector<double>{} : ay.ticks()) {  // no label: a strip, no y scale
    const double py = ay.map(t);
    out += fmt::format("<line class=\"grid\" x1=\"{0}\" y1=\"{1}\" x2=\"{2}\" y2=\"{1}\"/>"
                       "<text class=\"tick\" x=\"{3}\" y=\"{4}\" text-anchor=\"end\">{5}</text>\n",
                       coord(kLeft), coord(py), coord(kW - kRight), coord(kLeft - 6), coord(py + 4),
                       tick_label(t, ay.log));
  }
  out += fmt::format("<text class=\"axis\" x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n",
                     coord((kLeft + kW - kRight) / 2), coord(kH - 10), esc(spec.x_label));
  out += fmt::format("<text class=\"axis\" transform=\"translate(14 {}) rotate(-90)\" text-anchor=\"middle\">{}</text>\n",
                     coord((kTop + kH - kBottom) / 2), esc(spec.y_label));
  for (const HLine& h : spec.hlines) {
    if (!shown(h.y, spec.log_y)) continue;
    const double py = ay.map(h.y);
    out += fmt::format("<line class=\"hline\" x1=\"{0}\" y1=\"{1}\" x2=\"{2}\" y2=\"{1}\"/>"
                       "<text class=\"hlabel\" x=\"{3}\" y=\"{4}\" text-anchor=\"end\">{5}</text>\n",
                       coord(kLeft), coord(py), coord(kW - kRight), coord(kW - kRight - 4), coord(py - 4),
                       esc(h.label));
  }
  for (const VLine& v : spec.vlines) {
    if (!shown(v.x, spec.log_x) || v.x < ax.lo || v.x > ax.hi) continue;
    const double px = ax.map(v.x);
    out += fmt::format("<line class=\"vline {0}\" x1=\"{1}\" y1=\"{2}\" x2=\"{1}\" y2=\"{3}\"><title>{4}</title></line>"
                       "<text class=\"vlabel {0}\" x=\"{5}\" y=\"{6}\">{4}</text>\n",
                       v.css, coord(px), coord(kTop), coord(kH - kBottom), esc(v.label), coord(px + 3),
                       coord(kTop + 12 + 12.0 * static_cast<double>(&v - spec.vlines.data())));
  }
  return out;
}

std::vector<double> vline_xs(const PlotSpec& spec) {
  std::vector<double> xs;
  for (const VLine& v : spec.vlines) xs.push_back(v.x);
  return xs;
}

}  // namespace

std::string plot(const std::vector<Series>& series, const PlotSpec& spec) {
  std::vector<double> xs = vline_xs(spec), ys;
  std::uint64_t hidden = 0;
  for (const Series& s : series)
    for (const auto& [x, y] : s.points) {
      if (shown(x, spec.log_x) && shown(y, spec.log_y)) xs.push_back(x), ys.push_back(y);
      else ++hidden;
    }
  for (const HLine& h : spec.hlines) ys.push_back(h.y);
  const Axis ax = make_axis(xs, spec.log_x, kLeft, kW - kRight);
  const Axis ay = make_axis(ys, spec.log_y, kH - kBottom, kTop);
  std::string out = frame(ax, ay, spec);
  // The legend sits above the frame, right-aligned, where it covers no data.
  auto key_width = [](const Series& s) { return 28.0 + 6.2 * static_cast<double>(shorten(s.name, 26).size()); };
  double legend_x = kW - kRight;
  if (series.size() > 1)
    for (const Series& s : series) legend_x -= key_width(s);
  for (const Series& s : series) {
    std::string path;
    std::string marks;
    for (std::size_t i = 0; i < s.points.size(); ++i) {
      const auto [x, y] = s.points[i];
      if (!shown(x, spec.log_x) || !shown(y, spec.log_y)) continue;
      const double px = ax.map(x), py = ay.map(y);
      path += fmt::format("{}{} {}", path.empty() ? "M" : " L", coord(px), coord(py));
      marks += fmt::format("<circle class=\"mark {}\" cx=\"{}\" cy=\"{}\" r=\"3\"><title>{}: ({}, {})</title></circle>",
                           s.css, coord(px), coord(py), esc(s.name), num(x), num(y));
      if (i < s.labels.size() && !s.labels[i].empty()) {
        // Near the right edge the label ends at the point; neighbours' labels are staggered.
        const bool right = px > kW - kRight - 150;
        marks += fmt::format("<text class=\"plabel\" x=\"{}\" y=\"{}\"{}>{}</text>", coord(right ? px - 5 : px + 5),
                             coord(py - 5 + 12.0 * static_cast<double>(i % 3)), right ? " text-anchor=\"end\"" : "",
                             esc(s.labels[i]));
      }
    }
    if (s.line && !path.empty()) out += fmt::format("<path class=\"line {}\" d=\"{}\"/>\n", s.css, path);
    out += marks + "\n";
    if (!s.name.empty() && series.size() > 1) {
      out += fmt::format("<rect class=\"key {}\" x=\"{}\" y=\"{}\" width=\"12\" height=\"4\"/>"
                         "<text class=\"legend\" x=\"{}\" y=\"{}\">{}</text>\n",
                         s.css, coord(legend_x), coord(kTop - 10), coord(legend_x + 16), coord(kTop - 6),
                         esc(shorten(s.name, 26)));
      legend_x += key_width(s);
    }
  }
  if (hidden)
    out += fmt::format("<text class=\"note\" x=\"{}\" y=\"{}\">{} point(s) not shown (zero or negative on a log axis)</text>\n",
                       coord(kLeft + 4), coord(kTop + 14), hidden);
  return out + "</svg>\n";
}

std::string histogram(const std::vector<Column>& columns, const PlotSpec& spec, const std::string& css) {
  std::vector<double> xs = vline_xs(spec), ys{0.0};
  for (const Column& c : columns) xs.push_back(c.low), xs.push_back(c.high), ys.push_back(c.height);
  const Axis ax = make_axis(xs, false, kLeft, kW - kRight);
  const Axis ay = make_axis(ys, false, kH - kBottom, kTop);
  std::string out = frame(ax, ay, spec);
  for (const Column& c : columns) {
    const double x0 = ax.map(c.low), x1 = ax.map(c.high), y = ay.map(c.height), y0 = ay.map(0.0);
    out += fmt::format("<rect class=\"mark bar {}\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\">"
                       "<title>[{}, {}): {}</title></rect>\n",
                       css, coord(x0), coord(y), coord(std::max(1.0, x1 - x0 - 0.5)), coord(std::max(0.0, y0 - y)),
                       num(c.low), num(c.high), num(c.height));
  }
  return out + "</svg>\n";
}

std::string bar_chart(const std::vector<Bar>& bars, const std::string& title, const std::string& css) {
  const double row = 20, label_w = 190, note_w = 110, width = kW;
  const double height = kTop + row * static_cast<double>(bars.size()) + 10;
  double lo = 0, hi = 0;
  for (const Bar& b : bars)
    if (std::isfinite(b.value)) lo = std::min(lo, b.value), hi = std::max(hi, b.value);
  if (hi <= lo) hi = lo + 1;
  const double x0 = label_w, x1 = width - note_w;
  auto map = [&](double v) { return x0 + (v - lo) / (hi - lo) * (x1 - x0); };
  std::string out = fmt::format(
      "<svg class=\"plot bars\" viewBox=\"0 0 {} {}\" width=\"{}\" height=\"{}\" role=\"img\" aria-label=\"{}\" "
      "xmlns=\"http://www.w3.org/2000/svg\">\n<text class=\"title\" x=\"8\" y=\"20\">{}</text>\n",
      width, coord(height), width, coord(height), esc(title), esc(title));
  const double zero = map(0);
  for (std::size_t i = 0; i < bars.size(); ++i) {
    const Bar& b = bars[i];
    const double y = kTop + row * static_cast<double>(i);
    const double v = std::isfinite(b.value) ? b.value : 0;
    const double a = std::min(zero, map(v)), w = std::max(1.0, std::abs(map(v) - zero));
    out += fmt::format("<text class=\"tick\" x=\"{}\" y=\"{}\" text-anchor=\"end\">{}</text>"
                       "<rect class=\"mark bar {}\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\"><title>{}: {}</title></rect>"
                       "<text class=\"tick\" x=\"{}\" y=\"{}\">{}</text>\n",
                       coord(x0 - 6), coord(y + 13), esc(shorten(b.label, 30)), css, coord(a), coord(y + 3),
                       coord(w), coord(row - 6), esc(b.label), num(b.value), coord(x1 + 6), coord(y + 13),
                       esc(b.note.empty() ? num(b.value) : b.note));
  }
  out += fmt::format("<line class=\"axisline\" x1=\"{0}\" y1=\"{1}\" x2=\"{0}\" y2=\"{2}\"/>\n", coord(zero),
                     coord(kTop), coord(height - 6));
  return out + "</svg>\n";
}

}  // namespace apsolve::report_detail
