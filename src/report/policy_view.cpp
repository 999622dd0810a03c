// The report's policy section: pi_t(x, s) per phase t, state s and fixed part x (policy.hpp).
#include <algorithm>
#include <numeric>

#include <fmt/format.h>

#include "apsolve/properties.hpp"
#include "report/sections.hpp"
#include "report/svg.hpp"

namespace apsolve::report_detail {

std::string factor_values(const Model& model, std::uint32_t action, std::uint64_t mask) {
  std::string out;
  for (std::uint32_t k = 0; k < model.schedule.num_factors(); ++k) {
    if (!(mask >> k & 1)) continue;
    const Factor& f = model.factors[k];
    const std::uint32_t d = model.schedule.digit(action, k);
    out += fmt::format("{}{}={}", out.empty() ? "" : ", ", f.name, d < f.values.size() ? f.values[d] : std::to_string(d));
  }
  return out.empty() ? "—" : out;
}

namespace {

std::string free_names(const Model& model, std::uint32_t t) {
  std::string out;
  for (std::uint32_t k = 0; k < model.schedule.num_factors(); ++k)
    if (model.schedule.is_free(k, t)) out += (out.empty() ? "" : ", ") + model.factors[k].name;
  return out.empty() ? "none" : out;
}

// One cell: the free factors' choice; when it depends on the fixed part x (the previous
// action's fixed factors), the first few "fixed -> free" pairs.
// `rule`: a decision rule of phase t (PeriodicPolicy's table, or one step's of a StepPolicy).
std::string cell(const Model& model, const std::vector<std::uint32_t>& rule, std::uint32_t t, std::uint32_t s,
                 const ReportOptions& options) {
  const Schedule& sc = model.schedule;
  const std::uint32_t X = sc.fixed_count(t);
  const std::uint64_t free = sc.free_mask(t), fixed = ~free & ((std::uint64_t{1} << sc.num_factors()) - 1);
  const std::uint32_t* a = rule.data() + std::uint64_t{s} * X;
  bool same = true;
  for (std::uint32_t x = 1; x < X && same; ++x) same = sc.free_part(t, a[x]) == sc.free_part(t, a[0]);
  if (same) return esc(shorten(factor_values(model, a[0], free), 80));
  std::string out;
  const std::uint32_t shown = std::min(X, options.cell_entries);
  for (std::uint32_t x = 0; x < shown; ++x)
    out += fmt::format("{}<span class=\"fx\">{}</span> → {}", x ? "<br>" : "",
                       esc(shorten(factor_values(model, a[x], fixed), 40)),
                       esc(shorten(factor_values(model, a[x], free), 40)));
  if (X > shown) out += fmt::format("<br><span class=\"fx\">… {} more fixed parts</span>", X - shown);
  return out;
}

std::string distribution(const Model& model, const PeriodicPolicy& policy, std::uint32_t t,
                         const ReportOptions& options) {
  const Schedule& sc = model.schedule;
  std::vector<std::uint64_t> count(sc.free_count(t), 0);
  for (std::uint32_t a : policy.actions[t]) ++count[sc.free_part(t, a)];
  std::vector<std::uint32_t> order(count.size());
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(), [&](std::uint32_t i, std::uint32_t j) { return count[i] > count[j]; });
  while (!order.empty() && count[order.back()] == 0) order.pop_back();
  const double total = static_cast<double>(policy.actions[t].size());
  std::vector<Bar> bars;
  std::uint64_t other = 0, other_kinds = 0;
  for (std::size_t i = 0; i < order.size(); ++i) {
    const std::uint64_t c = count[order[i]];
    if (i < options.distribution_bars) {
      bars.push_back({factor_values(model, sc.compose(t, 0, order[i]), sc.free_mask(t)), static_cast<double>(c),
                      fmt::format("{} ({:.1f}%)", c, 100.0 * static_cast<double>(c) / total)});
    } else {
      other += c, ++other_kinds;
    }
  }
  if (other)
    bars.push_back({fmt::format("{} other choices", other_kinds), static_cast<double>(other),
                    fmt::format("{} ({:.1f}%)", other, 100.0 * static_cast<double>(other) / total)});
  return bar_chart(bars, fmt::format("phase t={}: choices of the free factors ({})", t, free_names(model, t)),
                   fmt::format("s{}", t % 6));
}

}  // namespace

std::string policy_section(const Model& model, const Solution& solution, const ReportOptions& options) {
  const Schedule& sc = model.schedule;
  const PeriodicPolicy& policy = solution.policy;
  const std::uint32_t L = sc.period(), S = model.num_states();
  const std::uint32_t phases = std::min(L, std::max(1u, options.table_phases));
  std::string out = "<section id=\"policy\">\n<h2>The periodic policy π<sub>0</sub> … π<sub>L−1</sub></h2>\n";
  out += "<p>At phase t factor k is free when t mod c<sub>k</sub> = 0; the other factors keep the previous "
         "action's values (its <em>fixed part</em>). A cell shows the values chosen for the free factors; "
         "where the choice depends on the fixed part, one line per fixed part (grey) → choice.</p>\n";
  out += "<table class=\"phases\"><thead><tr><th>phase t</th><th>free factors</th><th>fixed factors</th>"
         "<th>fixed parts X<sub>t</sub></th><th>free choices F<sub>t</sub></th></tr></thead><tbody>\n";
  for (std::uint32_t t = 0; t < phases; ++t) {
    std::string fixed;
    for (std::uint32_t k = 0; k < sc.num_factors(); ++k)
      if (!sc.is_free(k, t)) fixed += (fixed.empty() ? "" : ", ") + model.factors[k].name;
    out += fmt::format("<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n", t,
                       esc(free_names(model, t)), esc(fixed.empty() ? "—" : fixed), sc.fixed_count(t),
                       sc.free_count(t));
  }
  out += "</tbody></table>\n";
  if (phases < L)
    out += fmt::format("<p class=\"note\">L = {}: the table and charts show phases 0 … {}.</p>\n", L, phases - 1);

  const std::vector<std::uint64_t> rows = thin(S, std::max(1u, options.table_states));
  if (rows.size() < S)
    out += fmt::format("<p class=\"note\">{} states: the table shows {} of them, evenly spaced "
                       "(the first and the last included).</p>\n", S, rows.size());
  out += "<p class=\"search\"><label>Filter states <input id=\"policy-search\" type=\"search\" "
         "placeholder=\"state name\"></label> <span id=\"policy-count\"></span></p>\n";
  out += "<div class=\"scroll\"><table id=\"policy-table\" class=\"policy\"><thead><tr><th>state</th><th>V(s)</th>";
  for (std::uint32_t t = 0; t < phases; ++t)
    out += fmt::format("<th class=\"phase\" data-phase=\"{}\">t={}<br><span class=\"fx\">free: {}</span></th>", t, t,
                       esc(shorten(free_names(model, t), 40)));
  out += "</tr></thead><tbody>\n";
  for (std::uint64_t r : rows) {
    const auto s = static_cast<std::uint32_t>(r);
    out += fmt::format("<tr><td class=\"state\">{}</td><td class=\"num\">{}</td>", esc(shorten(model.states[s], 60)),
                       num(solution.values[s]));
    for (std::uint32_t t = 0; t < phases; ++t) out += "<td>" + cell(model, policy.actions[t], t, s, options) + "</td>";
    out += "</tr>\n";
  }
  out += "</tbody></table></div>\n<h3>Distribution of the choices per phase</h3>\n"
         "<p>Over every (state, fixed part) entry of π<sub>t</sub>.</p>\n<div class=\"charts\">\n";
  for (std::uint32_t t = 0; t < phases; ++t) out += distribution(model, policy, t, options);
  return out + "</div>\n</section>\n";
}

std::string step_policy_section(const Model& model, const Solution& solution, const ReportOptions& options) {
  if (!solution.step_policy) return "";
  const StepPolicy& steps = *solution.step_policy;
  const Schedule& sc = model.schedule;
  const std::uint32_t S = model.num_states(), k = steps.steps();
  const std::uint32_t shown = std::min(k, std::max(1u, options.table_phases));
  std::string out = "<section id=\"step-policy\">\n<h2>The policy per step</h2>\n";
  if (k == 0) return out + "<p class=\"note\">k = 0: no step is taken, no rule is needed.</p>\n</section>\n";
  out += fmt::format("<p>A step-bounded property is optimised by one decision rule per step i = 0 … {} (phase i mod L "
                     "= i mod {}), which need not repeat with the period. A cell is as in the table above.</p>\n",
                     k - 1, sc.period());
  if (shown < k) out += fmt::format("<p class=\"note\">{} steps: the table shows steps 0 … {}.</p>\n", k, shown - 1);
  const std::vector<std::uint64_t> rows = thin(S, std::max(1u, options.table_states));
  if (rows.size() < S) out += fmt::format("<p class=\"note\">{} states: {} of them, as above.</p>\n", S, rows.size());
  out += "<div class=\"scroll\"><table id=\"step-policy-table\" class=\"policy\"><thead><tr><th>state</th>";
  for (std::uint32_t i = 0; i < shown; ++i)
    out += fmt::format("<th class=\"step\" data-step=\"{}\">i={}<br><span class=\"fx\">t={}</span></th>", i, i, i % sc.period());
  out += "</tr></thead><tbody>\n";
  for (std::uint64_t r : rows) {
    const auto s = static_cast<std::uint32_t>(r);
    out += fmt::format("<tr><td class=\"state\">{}</td>", esc(shorten(model.states[s], 60)));
    for (std::uint32_t i = 0; i < shown; ++i) out += "<td>" + cell(model, steps.actions[i], i % sc.period(), s, options) + "</td>";
    out += "</tr>\n";
  }
  return out + "</tbody></table></div>\n</section>\n";
}

}  // namespace apsolve::report_detail
