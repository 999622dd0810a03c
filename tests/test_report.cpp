// The HTML report (apsolve/report.hpp): what it shows, that it escapes the model's names, and
// that its size stays bounded for a 10^6-state model (sampled, never dumped). The page in a
// real browser: tests/report_browser.py.
#include <doctest/doctest.h>

#include <cmath>
#include <set>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "apsolve/analysis.hpp"
#include "apsolve/errors.hpp"
#include "apsolve/generators.hpp"
#include "apsolve/properties.hpp"
#include "apsolve/request.hpp"
#include "apsolve/report.hpp"
#include "apsolve/solvers.hpp"
#include "test_support.hpp"

using namespace apsolve;

namespace {

std::size_t count(const std::string& page, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = page.find(what); at != std::string::npos; at = page.find(what, at + what.size())) ++n;
  return n;
}

std::string between(const std::string& page, const std::string& open, const std::string& close) {
  const std::size_t a = page.find(open);
  REQUIRE(a != std::string::npos);
  const std::size_t b = page.find(close, a);
  REQUIRE(b != std::string::npos);
  return page.substr(a, b - a);
}

Solution solution_of(const Model& m, const SolveResult& r) {
  Solution s;
  s.model = m.name, s.method = r.method, s.discount = m.discount;
  s.persistence = m.schedule.persistence(), s.period = m.period();
  s.converged = r.outcome.converged(), s.objective = r.objective;
  s.states = m.states, s.values = r.values, s.error_bound = r.outcome.error_bound;
  s.policy = r.policy, s.seconds = r.outcome.seconds, s.iterations = r.outcome.iterations;
  s.extra["status"] = to_string(r.outcome.status);
  s.extra["tolerance"] = 1e-8;
  nlohmann::json h = nlohmann::json::array();
  for (const IterationRecord& i : r.history)
    h.push_back({{"iteration", i.iteration}, {"residual", i.residual}, {"bound", i.bound}});
  s.extra["statistics"] = h;
  return s;
}

// Every state steps to the next one whatever the action: a large model built without a solve.
Model ring(std::uint32_t S) {
  Model m;
  m.name = "ring";
  m.discount = 0.9;
  m.states = index_names(S);
  m.factors = {{"a", {"0", "1"}, 1}, {"b", {"p", "q", "r"}, 2}};
  m.rebuild_schedule();
  const std::uint32_t A = m.num_actions();
  TransitionMatrix::Arrays arr;
  arr.group_start.resize(S + 1);
  arr.row_start.resize(std::uint64_t{S} * A + 1);
  arr.column.resize(std::uint64_t{S} * A);
  arr.value.assign(std::uint64_t{S} * A, 1.0);
  for (std::uint32_t s = 0; s <= S; ++s) arr.group_start[s] = std::uint64_t{s} * A;
  for (std::uint64_t r = 0; r <= std::uint64_t{S} * A; ++r) arr.row_start[r] = r;
  for (std::uint64_t r = 0; r < std::uint64_t{S} * A; ++r) arr.column[r] = static_cast<std::uint32_t>((r / A + 1) % S);
  m.transitions = TransitionMatrix::from_checked_arrays(std::move(arr));
  m.reward.assign(std::uint64_t{S} * A, 1.0);
  m.initial.assign(S, 1.0 / S);
  return m;
}

}  // namespace

TEST_CASE("the Figure-1 report shows the objective, one policy column per phase and the reached chain") {
  const Model m = make_figure1();
  const SolveResult r = solve_ap_pi(m);
  const Solution sol = solution_of(m, r);
  const std::string page = render_report(m, sol);
  CHECK(page.find(fmt::format("id=\"objective\">{:.10g}<", r.objective)) != std::string::npos);
  CHECK(page.find(fmt::format("≤ {:.3g}", r.outcome.error_bound)) != std::string::npos);
  CHECK(count(page, "<th class=\"phase\"") == m.period());
  // One table row per state (4 states, no sampling).
  CHECK(count(between(page, "<table id=\"policy-table\"", "</table>"), "<td class=\"state\">") == m.num_states());
  // The chain's nodes are the reached (phase, state) pairs.
  const Reachability reach = reachable_states(m, r.policy);
  std::set<std::pair<std::uint32_t, std::uint32_t>> pairs;
  for (std::uint32_t t = 0; t < m.period(); ++t)
    for (std::uint64_t i = 0; i < reach.node_reached[t].size(); ++i)
      if (reach.node_reached[t][i]) pairs.emplace(t, static_cast<std::uint32_t>(i / m.schedule.fixed_count(t)));
  CHECK(count(between(page, "<svg class=\"chain\"", "</svg>"), "<g class=\"node\">") == pairs.size());
  // The convergence plot has one mark per recorded bound and residual.
  std::size_t drawable = 0;  // a log axis shows finite positive numbers
  for (const IterationRecord& i : r.history)
    drawable += (std::isfinite(i.bound) && i.bound > 0) + (std::isfinite(i.residual) && i.residual > 0);
  CHECK(drawable > 0);
  CHECK(count(between(page, "<section id=\"convergence\"", "</section>"), "<circle class=\"mark") == drawable);
  // Nothing leaves the page: no external source, style or link.
  CHECK(page.find("src=") == std::string::npos);
  CHECK(page.find("https:") == std::string::npos);
  CHECK(page.find("href=\"http") == std::string::npos);
}

TEST_CASE("the report escapes the model's names and shows a property's result when present") {
  Model m = make_figure1();
  m.name = "<script>alert(1)</script>";
  m.states[0] = "\"><img src=x>";
  const SolveResult r = solve_ap_pi(m);
  Solution sol = solution_of(m, r);
  CHECK(render_report(m, sol).find("id=\"property\"") == std::string::npos);
  sol.extra["property"] = "Pmax=? [ F \"goal\" ]";
  sol.extra["result"] = 0.8125;
  sol.extra["bounds"] = {0.8125, 0.8125000001};
  const std::string page = render_report(m, sol);
  CHECK(page.find("<script>alert") == std::string::npos);
  CHECK(page.find("<img") == std::string::npos);
  CHECK(page.find("&lt;script&gt;alert(1)&lt;/script&gt;") != std::string::npos);
  CHECK(page.find("id=\"property-result\">0.8125<") != std::string::npos);
  CHECK(page.find("[0.8125, 0.8125000001]") != std::string::npos);
  CHECK(page.find("Pmax=? [ F &quot;goal&quot; ]") != std::string::npos);
}

TEST_CASE("a 10^6-state report is sampled: a few MB at most, the first and last states shown") {
  constexpr std::uint32_t S = 1'000'000;
  const Model m = ring(S);
  Solution sol;
  sol.model = m.name, sol.method = "ap-pi", sol.discount = m.discount, sol.period = m.period();
  sol.persistence = m.schedule.persistence();
  sol.states = m.states;
  sol.values.resize(S);
  for (std::uint32_t s = 0; s < S; ++s) sol.values[s] = std::sin(s * 1e-3);
  sol.policy.actions.resize(m.period());
  for (std::uint32_t t = 0; t < m.period(); ++t) {
    const std::uint32_t X = m.schedule.fixed_count(t);
    sol.policy.actions[t].resize(std::uint64_t{S} * X);
    for (std::uint64_t i = 0; i < sol.policy.actions[t].size(); ++i)
      sol.policy.actions[t][i] = m.schedule.compose(t, static_cast<std::uint32_t>(i % X),
                                                    static_cast<std::uint32_t>(i / X % m.schedule.free_count(t)));
  }
  nlohmann::json h = nlohmann::json::array();
  for (int i = 1; i <= 20000; ++i) h.push_back({{"iteration", i}, {"residual", std::pow(0.999, i)}, {"bound", 2 * std::pow(0.999, i)}});
  sol.extra["statistics"] = h;
  sol.extra["tolerance"] = 1e-8;
  const ReportOptions options;
  const std::string page = render_report(m, sol, {}, options);
  MESSAGE("page of a 10^6-state model: " << page.size() << " bytes");
  CHECK(page.size() < 3'000'000);
  const std::string table = between(page, "<table id=\"policy-table\"", "</table>");
  CHECK(count(table, "<td class=\"state\">") == options.table_states);
  CHECK(table.find("<td class=\"state\">0</td>") != std::string::npos);
  CHECK(table.find("<td class=\"state\">999999</td>") != std::string::npos);
  CHECK(count(page, "<th class=\"phase\"") == m.period());
  CHECK(page.find("<svg class=\"chain\"") == std::string::npos);  // too large to draw
  CHECK(count(between(page, "<section id=\"convergence\"", "</section>"), "<circle class=\"mark") == 2 * options.plot_points);
  CHECK(page.find("histogram of V(s), 1000000 states") != std::string::npos);
}

TEST_CASE("the comparison comes from ap-compare/1; a broken row names its place") {
  const nlohmann::json doc = {{"format", "ap-compare/1"}, {"model", "m"}, {"rows", {
      {{"method", "ap-pi"}, {"objective", 2.5}, {"gap", 0.0}, {"states", 4}, {"actions", 16}, {"entries", 20},
       {"seconds", 0.01}, {"peak_rss_bytes", 1 << 20}, {"converged", true}},
      {{"method", "naive"}, {"objective", 0.0}, {"gap", 2.5}, {"states", 4}, {"actions", 16}, {"entries", 20},
       {"seconds", 0.02}, {"peak_rss_bytes", 2 << 20}, {"converged", true}},
      {{"method", "exhaustive"}, {"skipped", "over the budget"}}}}};
  const Model m = make_figure1();
  const SolveResult r = solve_ap_pi(m);
  ReportExtras extras;
  extras.compare = doc;
  const std::string page = render_report(m, solution_of(m, r), extras);
  const std::string section = between(page, "<section id=\"compare\"", "</section>");
  CHECK(section.find("skipped: over the budget") != std::string::npos);
  CHECK(count(section, "<td class=\"num\">2.5</td>") == 2);  // AP-PI's objective, naive's gap
  CHECK(count(section, "<circle class=\"mark") == 2);           // one point per method that ran
  CHECK(render_report(m, solution_of(m, r)).find("<section id=\"compare\"") == std::string::npos);

  extras.compare["rows"][1].erase("gap");
  extras.compare_source = "c.json";
  try {
    render_report(m, solution_of(m, r), extras);
    FAIL("no error");
  } catch (const InputError& e) {
    CHECK(e.file() == "c.json");
    CHECK(e.pointer() == "/rows/1/gap");
  }
  extras.compare = doc;
  extras.compare["rows"][0]["states"] = -4;
  CHECK_THROWS_AS(render_report(m, solution_of(m, r), extras), InputError);
}

TEST_CASE("a step-bounded property's report has a state x step table; a broken one names its place") {
  const Model m = make_figure1();
  const PropertyResult r = check_property(m, "Rmax=? [ C<=8 ]");
  Solution sol = property_solution(m, r);
  const std::string page = render_report(m, sol);
  const std::string table = between(page, "<table id=\"step-policy-table\"", "</table>");
  CHECK(count(table, "<th class=\"step\"") == 8);
  CHECK(count(table, "<td class=\"state\">") == m.num_states());
  // Steps 0 and 6 share phase 0 but not their rule in state s1 (the reward is collected early).
  REQUIRE(r.steps.actions[0][1] != r.steps.actions[6][1]);
  const std::string s1 = between(table, "<td class=\"state\">s1</td>", "</tr>");
  std::vector<std::string> cells;
  for (std::size_t at = s1.find("<td>"); at != std::string::npos; at = s1.find("<td>", at + 4))
    cells.push_back(s1.substr(at, s1.find("</td>", at) - at));
  REQUIRE(cells.size() == 8);
  CHECK(cells[0] != cells[6]);
  // A discounted solution has no such section; a stored one comes back with its rules, and a
  // malformed rule is refused as the solution is read, naming the file.
  CHECK(render_report(m, solution_of(m, solve_ap_pi(m))).find("step-policy") == std::string::npos);
  nlohmann::json doc = solution_to_json(sol, m);
  CHECK(solution_from_json(doc, "stored.json", m).step_policy.value().actions == r.steps.actions);
  doc["step_policy"]["steps"][2]["actions"][0] = {9};
  CHECK_THROWS_WITH_AS(solution_from_json(doc, "stored.json", m), doctest::Contains("stored.json: at /step_policy/steps/2/actions/0"),
                       InputError);
}

TEST_CASE("the simulation's returns are drawn as their histogram with the exact objective") {
  const Model m = make_figure1();
  const SolveResult r = solve_ap_pi(m);
  ReportExtras extras;
  extras.simulation = simulate(m, r.policy, {300, 200, 7, nullptr});
  const std::string page = render_report(m, solution_of(m, r), extras);
  const std::string part = between(page, "<div id=\"simulation-returns\"", "</div>");
  CHECK(count(part, "<rect class=\"mark bar") == extras.simulation->returns.bins().size());
  CHECK(part.find(fmt::format("exact {}", fmt::format("{:.6g}", r.objective))) != std::string::npos);
  CHECK(count(part, "<line class=\"vline") == 3);
}

TEST_CASE("the convergence is drawn per evaluation cycle too, where cycles and iterations differ") {
  // Figure 1's chain is evaluated in one cycle per iteration; a random model needs several.
  RandomOptions ro;
  ro.states = 200;
  const Model m = make_random(ro);
  SolveOptions o;
  o.evaluation = Evaluation::sweeps;
  const SolveResult r = solve_ap_pi(m, o);
  Solution sol = solution_of(m, r);
  std::size_t drawable = 0;
  bool differs = false;
  for (std::size_t i = 0; i < r.history.size(); ++i) {
    const IterationRecord& h = r.history[i];
    sol.extra["statistics"][i]["sweeps"] = h.sweeps;
    if (h.sweeps == 0) continue;
    differs = differs || h.sweeps != h.iteration;
    drawable += (std::isfinite(h.bound) && h.bound > 0) + (std::isfinite(h.residual) && h.residual > 0);
  }
  REQUIRE(differs);
  const std::string page = render_report(m, sol);
  CHECK(count(between(page, "<div id=\"convergence-cycles\"", "</div>"), "<circle class=\"mark") == drawable);
  // Without the cycle counts (or with one cycle per iteration) the second plot is left out.
  CHECK(render_report(m, solution_of(m, r)).find("convergence-cycles") == std::string::npos);
}
