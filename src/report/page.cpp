// The report page: summary, answer, convergence, policy, chain, values, comparison and
// simulation, with the page's CSS and its one small script inline.
#include <algorithm>
#include <cmath>
#include <optional>

#include <fmt/format.h>

#include "apsolve/errors.hpp"
#include "apsolve/report.hpp"
#include "apsolve/version.hpp"
#include "report/sections.hpp"
#include "report/svg.hpp"

namespace apsolve {

namespace report_detail {
namespace {

using nlohmann::json;

// Extras come from a file: anything of an unexpected type is left out, never an error.
std::optional<double> number(const json& obj, const char* key) {
  if (!obj.is_object()) return std::nullopt;
  const auto it = obj.find(key);
  if (it == obj.end() || !it->is_number()) return std::nullopt;
  return it->get<double>();
}
std::string text(const json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_number()) return num(v.get<double>());
  return v.dump();
}
std::string row(const std::string& key, const std::string& value_html) {
  return fmt::format("<tr><th>{}</th><td>{}</td></tr>\n", key, value_html);
}

const char* kStyle = R"(
body{font-family:system-ui,-apple-system,"Segoe UI",sans-serif;margin:0 auto;max-width:1100px;padding:16px 24px;color:#1b1f24;background:#fff}
h1{font-size:1.5em;margin:.2em 0}h2{font-size:1.2em;border-bottom:1px solid #d0d7de;padding-bottom:4px;margin-top:1.6em}
h3{font-size:1.05em}table{border-collapse:collapse;margin:.5em 0}th,td{border:1px solid #d0d7de;padding:3px 8px;text-align:left;vertical-align:top}
thead th{background:#f6f8fa}table.kv th{background:#f6f8fa;font-weight:600;white-space:nowrap}td.num{font-variant-numeric:tabular-nums;text-align:right}
.answer{border:2px solid #1f6feb;border-radius:6px;padding:10px 16px;margin:1em 0;background:#f3f8ff}
.answer .big{font-size:1.6em;font-weight:700;font-variant-numeric:tabular-nums}.bad{color:#cf222e;font-weight:600}.good{color:#1a7f37;font-weight:600}
.note{color:#57606a;font-size:.92em}.fx{color:#6e7781;font-size:.9em}.scroll{overflow-x:auto;max-height:640px;overflow-y:auto}
.charts{display:flex;flex-wrap:wrap;gap:8px}svg{max-width:100%;height:auto;font-size:11px}
svg .title{font-size:13px;font-weight:600}svg .frame{fill:none;stroke:#8c959f}svg .grid{stroke:#eaeef2}
svg .tick,svg .axis,svg .legend,svg .plabel,svg .note{fill:#424a53}svg .axis{font-size:12px}svg .hline{stroke:#cf222e;stroke-dasharray:5 4}
svg .hlabel{fill:#cf222e}svg .vline{stroke-width:1.6;stroke-dasharray:4 3}svg text.vlabel{stroke:none}svg .line{fill:none;stroke-width:1.8}svg .axisline{stroke:#57606a}
.s0{stroke:#0969da;fill:#0969da}.s1{stroke:#bc4c00;fill:#bc4c00}.s2{stroke:#1a7f37;fill:#1a7f37}.s3{stroke:#8250df;fill:#8250df}
.s4{stroke:#bf3989;fill:#bf3989}.s5{stroke:#4d2d00;fill:#4d2d00}path.line{fill:none}rect.bar{stroke:none}
svg.chain .node circle{fill:#ddf4ff;stroke:#0969da;stroke-width:1.5}svg.chain .edge{fill:none;stroke:#57606a;stroke-width:1.2}
svg.chain .arrowhead{fill:#57606a}svg.chain .elabel{fill:#57606a;font-size:10px}svg.chain .phasehead{font-weight:600;font-size:12px}
.property{border-color:#8250df;background:#fbf7ff}footer{margin-top:2em;color:#6e7781;font-size:.85em}
)";

// Filters the policy table's rows by state name; the static page needs none of it.
const char* kScript = R"(
(function(){var box=document.getElementById('policy-search');var table=document.getElementById('policy-table');
if(!box||!table)return;var rows=table.tBodies[0].rows;var count=document.getElementById('policy-count');
function apply(){var q=box.value.trim().toLowerCase();var shown=0;for(var i=0;i<rows.length;i++){
var hit=rows[i].cells[0].textContent.toLowerCase().indexOf(q)>=0;rows[i].style.display=hit?'':'none';if(hit)shown++;}
count.textContent=q?shown+' of '+rows.length+' rows':'';}box.addEventListener('input',apply);})();
)";

// One row of ap-compare/1 (docs/cli.md, "Baselines and --compare").
struct CompareRow {
  std::string method, skipped;  // skipped: why it did not run ("" when it ran)
  double objective = 0.0, gap = 0.0, seconds = 0.0;
  std::uint64_t states = 0, actions = 0, entries = 0, peak_rss_bytes = 0;
  bool converged = false;
};

std::vector<CompareRow> compare_rows(const nlohmann::json& doc, const std::string& file) {
  if (!doc.is_object() || !doc.contains("format") || doc["format"] != "ap-compare/1")
    throw InputError(file, "/format", "an ap-compare/1 document must have \"format\": \"ap-compare/1\"");
  if (!doc.contains("rows") || !doc["rows"].is_array()) throw InputError(file, "/rows", "rows must be an array");
  std::vector<CompareRow> rows;
  for (std::size_t i = 0; i < doc["rows"].size(); ++i) {
    const nlohmann::json& r = doc["rows"][i];
    const std::string at = fmt::format("/rows/{}", i);
    if (!r.is_object() || !r.contains("method") || !r["method"].is_string())
      throw InputError(file, at + "/method", "each row needs a method name");
    CompareRow row;
    row.method = r["method"].get<std::string>();
    if (r.contains("skipped")) {
      row.skipped = r["skipped"].is_string() ? r["skipped"].get<std::string>() : r["skipped"].dump();
    } else {
      auto need = [&](const char* key) -> const nlohmann::json& {
        if (!r.contains(key) || !r[key].is_number()) throw InputError(file, at + "/" + key, std::string(key) + " must be a number");
        return r[key];
      };
      auto count = [&](const char* key) {
        if (!r.contains(key) || !(r[key].is_number_unsigned() ||
                                   (r[key].is_number_integer() && r[key].get<std::int64_t>() >= 0)))
          throw InputError(file, at + "/" + key, std::string(key) + " must be a count (an integer >= 0)");
        return r[key].get<std::uint64_t>();
      };
      row.objective = need("objective").get<double>(), row.gap = need("gap").get<double>();
      row.seconds = need("seconds").get<double>();
      row.states = count("states"), row.actions = count("actions"), row.entries = count("entries");
      row.peak_rss_bytes = count("peak_rss_bytes");
      row.converged = r.contains("converged") && r["converged"].is_boolean() && r["converged"].get<bool>();
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

std::string summary(const Model& model, const ReportExtras& extras) {
  std::string out = "<section id=\"summary\">\n<h2>What was solved</h2>\n<table class=\"kv\">\n";
  out += row("model", esc(model.name) + (extras.model_path.empty() ? "" : " <span class=\"fx\">(" + esc(extras.model_path) + ")</span>"));
  if (!model.description.empty()) out += row("description", esc(shorten(model.description, 400)));
  if (!extras.solution_path.empty()) out += row("solution", esc(extras.solution_path));
  out += row("sizes", fmt::format("{} states, {} joint actions, {} (s,a) pairs, {} transition entries", model.num_states(),
                                  model.num_actions(), model.transitions.num_rows(), model.transitions.nnz()));
  out += row("period", fmt::format("L = lcm(c) = {}", model.period()));
  out += row("discount", fmt::format("γ = {}", num(model.discount)));
  out += "</table>\n<table class=\"factors\"><thead><tr><th>factor</th><th>values</th><th>persistence c<sub>k</sub></th>"
         "<th>free at phases</th></tr></thead><tbody>\n";
  for (std::uint32_t k = 0; k < model.factors.size(); ++k) {
    const Factor& f = model.factors[k];
    std::string values;
    for (std::size_t i = 0; i < f.values.size() && i < 8; ++i) values += (i ? ", " : "") + f.values[i];
    if (f.values.size() > 8) values += fmt::format(", … ({} values)", f.values.size());
    std::string phases;
    for (std::uint32_t t = 0; t < model.period() && t < 16 * f.persistence; t += f.persistence)
      phases += (phases.empty() ? "" : ", ") + std::to_string(t);
    if (model.period() > 16 * f.persistence) phases += ", …";
    out += fmt::format("<tr><td>{}</td><td>{}</td><td class=\"num\">{}</td><td>{}</td></tr>\n", esc(f.name),
                       esc(shorten(values, 120)), f.persistence, phases);
  }
  return out + "</tbody></table>\n</section>\n";
}

std::string answer(const Solution& sol) {
  const json& x = sol.extra;
  std::string status = x.contains("status") && x["status"].is_string() ? x["status"].get<std::string>()
                                                                        : (sol.converged ? "converged" : "not converged");
  std::string out = "<section id=\"answer\">\n<h2>The answer</h2>\n";
  if (x.contains("property")) {
    out += "<div class=\"answer property\" id=\"property\">\n";
    out += "<div>property <code>" + esc(shorten(text(x["property"]), 400)) + "</code></div>\n";
    if (x.contains("result")) out += "<div>result <span class=\"big\" id=\"property-result\">" + esc(text(x["result"])) + "</span></div>\n";
    if (x.contains("bounds") && x["bounds"].is_array() && x["bounds"].size() == 2 && x["bounds"][0].is_number() &&
        x["bounds"][1].is_number())
      out += fmt::format("<div>certified enclosure [{}, {}] (width {})</div>\n", fmt::format("{:.10g}", x["bounds"][0].get<double>()),
                         fmt::format("{:.10g}", x["bounds"][1].get<double>()),
                         num(x["bounds"][1].get<double>() - x["bounds"][0].get<double>()));
    else if (x.contains("bounds"))
      out += "<div>bounds " + esc(shorten(text(x["bounds"]), 400)) + "</div>\n";
    out += "</div>\n";
  }
  out += "<div class=\"answer\">\n";
  out += fmt::format("<div>objective J = Σ<sub>s</sub> initial(s) V(s): <span class=\"big\" id=\"objective\">{:.10g}</span></div>\n",
                     sol.objective);
  if (sol.error_bound)
    out += fmt::format("<div id=\"bound\">certified bound max<sub>s</sub> |V(s) − V*(s)| ≤ {:.3g}</div>\n", *sol.error_bound);
  else if (const auto eb = number(x, "evaluation_error_bound"))
    out += fmt::format("<div id=\"bound\">exact value of the produced policy (evaluation bound {:.3g}); no bound on "
                       "the distance to the optimum</div>\n", *eb);
  out += fmt::format("<div>method <b>{}</b>, status <span class=\"{}\">{}</span></div>\n", esc(sol.method),
                     sol.converged ? "good" : "bad", esc(status));
  std::string work = fmt::format("{} iteration(s)", sol.iterations);
  if (const auto sw = number(x, "sweeps")) work += fmt::format(", {} sweep(s)", static_cast<std::uint64_t>(*sw));
  if (x.contains("evaluation") && x["evaluation"].is_string() && x["evaluation"] != "none")
    work += ", evaluation " + esc(x["evaluation"].get<std::string>());
  out += fmt::format("<div>{}, {:.3f} s{}</div>\n", work, sol.seconds,
                     number(x, "tolerance") ? fmt::format(", tolerance {}", num(*number(x, "tolerance"))) : "");
  return out + "</div>\n</section>\n";
}

std::string convergence(const Solution& sol, const ReportOptions& options) {
  std::string out = "<section id=\"convergence\">\n<h2>How it converged</h2>\n";
  const json& x = sol.extra;
  if (!x.contains("statistics") || !x["statistics"].is_array() || x["statistics"].empty())
    return out + "<p class=\"note\">This solution holds no per-iteration history (the baselines and evaluations keep none).</p>\n</section>\n";
  const json& h = x["statistics"];
  Series bound{"certified bound", "s0", {}}, residual{"residual ‖W − T W‖", "s1", {}};
  for (std::uint64_t i : thin(h.size(), options.plot_points)) {
    const json& r = h[i];
    const double it = number(r, "iteration").value_or(static_cast<double>(i + 1));
    if (const auto b = number(r, "bound")) bound.points.emplace_back(it, *b);
    if (const auto res = number(r, "residual")) residual.points.emplace_back(it, *res);
  }
  PlotSpec spec{"certified bound and residual per iteration", "iteration", "log scale", false, true, {}, {}};
  if (const auto tol = number(x, "tolerance")) spec.hlines.push_back({*tol, "tolerance " + num(*tol)});
  out += fmt::format("<p>{} iteration(s){}; each point is one improvement (AP-PI) or one cycle (AP-VI), "
                     "after its evaluation sweeps.</p>\n",
                     h.size(), h.size() > options.plot_points ? fmt::format(" ({} drawn, evenly spaced)", options.plot_points) : "");
  out += plot({bound, residual}, spec);
  // The same history against the evaluation cycles (sweeps of H_t) done so far: where the work
  // went. Only when it differs from the first plot (AP-VI counts one cycle per iteration; a
  // direct or Krylov evaluation runs none).
  Series cycle_bound{"certified bound", "s0", {}}, cycle_residual{"residual ‖W − T W‖", "s1", {}};
  bool differs = false;
  for (std::uint64_t i : thin(h.size(), options.plot_points)) {
    const auto sweeps = number(h[i], "sweeps");
    if (!sweeps || *sweeps <= 0) continue;
    differs = differs || *sweeps != number(h[i], "iteration").value_or(-1.0);
    if (const auto b = number(h[i], "bound")) cycle_bound.points.emplace_back(*sweeps, *b);
    if (const auto res = number(h[i], "residual")) cycle_residual.points.emplace_back(*sweeps, *res);
  }
  if (differs && !cycle_bound.points.empty()) {
    spec.title = "certified bound and residual per evaluation cycle";
    spec.x_label = "evaluation cycles so far";
    out += "<div id=\"convergence-cycles\"><p>The same iterations placed at the evaluation cycles run so far "
           "(one cycle: L one-step backups H<sub>t</sub>); the solver records the bound after each improvement.</p>\n" +
           plot({cycle_bound, cycle_residual}, spec) + "</div>\n";
  }
  const json& last = h.back();
  out += "<table><thead><tr><th>last iteration</th><th>sweeps</th><th>changed</th><th>residual</th><th>bound</th><th>s</th></tr></thead><tbody><tr>";
  for (const char* k : {"iteration", "sweeps", "changed", "residual", "bound", "seconds"})
    out += "<td class=\"num\">" + (last.is_object() && last.contains(k) ? esc(text(last[k])) : "—") + "</td>";
  return out + "</tr></tbody></table>\n</section>\n";
}

std::string values(const Model& model, const Solution& sol, const ReportOptions& options) {
  std::string out = "<section id=\"values\">\n<h2>Values per state</h2>\n";
  const std::uint32_t S = model.num_states();
  if (S <= options.value_bars) {
    std::vector<Bar> bars;
    for (std::uint32_t s = 0; s < S; ++s) bars.push_back({model.states[s], sol.values[s], ""});
    return out + bar_chart(bars, "V(s) at phase 0") + "</section>\n";
  }
  std::vector<double> sorted = sol.values;
  std::sort(sorted.begin(), sorted.end());
  Series profile{"V sorted", "s0", {}};
  for (std::uint64_t i : thin(S, options.plot_points))
    profile.points.emplace_back(static_cast<double>(i + 1), sorted[i]);
  out += plot({profile}, {"sorted profile of V(s) at phase 0", "rank", "V(s)", false, false, {}, {}});
  constexpr int kBins = 30;
  const double lo = sorted.front(), hi = sorted.back(), w = hi > lo ? (hi - lo) / kBins : 1;
  std::vector<std::uint64_t> count(kBins, 0);
  for (double v : sorted) ++count[std::min(kBins - 1, static_cast<int>((v - lo) / w))];
  std::vector<Bar> bars;
  for (int b = 0; b < kBins; ++b)
    if (hi > lo || b == 0)
      bars.push_back({fmt::format("[{}, {})", num(lo + w * b), num(lo + w * (b + 1))), static_cast<double>(count[b]), ""});
  return out + bar_chart(bars, fmt::format("histogram of V(s), {} states", S), "s2") + "</section>\n";
}

std::string comparison(const std::vector<CompareRow>& rows) {
  std::string out = "<section id=\"compare\">\n<h2>Methods compared</h2>\n<p>AP-PI solves the persistent model "
                    "itself; the baselines of Section 3 either build a larger problem or lose value.</p>\n";
  out += "<table class=\"compare\"><thead><tr><th>method</th><th>objective</th><th>gap</th><th>states</th><th>actions</th>"
         "<th>entries</th><th>seconds</th><th>peak memory</th></tr></thead><tbody>\n";
  Series pts{"methods", "s0", {}, false, {}};
  std::vector<Bar> gap, built, time, memory;
  for (const CompareRow& r : rows) {
    if (!r.skipped.empty()) {
      out += fmt::format("<tr><td>{}</td><td colspan=\"7\" class=\"note\">skipped: {}</td></tr>\n", esc(r.method), esc(r.skipped));
      continue;
    }
    out += fmt::format("<tr><td>{}</td><td class=\"num\">{:.10g}</td><td class=\"num\">{}</td><td class=\"num\">{}</td>"
                       "<td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{:.3f}</td><td class=\"num\">{:.1f} MiB</td></tr>\n",
                       esc(r.method), r.objective, num(r.gap), r.states, r.actions, r.entries, r.seconds,
                       static_cast<double>(r.peak_rss_bytes) / 1048576.0);
    pts.points.emplace_back(static_cast<double>(r.states), r.objective);
    pts.labels.push_back(fmt::format("{} (gap {})", r.method, num(r.gap)));
    gap.push_back({r.method, r.gap, num(r.gap)});
    built.push_back({r.method, static_cast<double>(r.states), fmt::format("{} states", r.states)});
    time.push_back({r.method, r.seconds, fmt::format("{:.3f} s", r.seconds)});
    memory.push_back({r.method, static_cast<double>(r.peak_rss_bytes) / 1048576.0,
                      fmt::format("{:.1f} MiB", static_cast<double>(r.peak_rss_bytes) / 1048576.0)});
  }
  out += "</tbody></table>\n<div class=\"charts\">\n";
  out += plot({pts}, {"objective against the states each method solved", "states built (log scale)", "objective", true, false, {}, {}});
  out += bar_chart(gap, "value lost: AP-PI's objective minus the method's", "s4") +
         bar_chart(built, "states of the problem solved", "s2") + bar_chart(time, "wall time", "s1") +
         bar_chart(memory, "peak resident memory", "s3");
  return out + "</div>\n</section>\n";
}

std::string simulation(const Solution& sol, const SimulationResult& r, std::uint64_t seed) {
  const double bound = sol.error_bound.value_or(number(sol.extra, "evaluation_error_bound").value_or(0.0));
  const double exact = sol.objective;
  const bool inside = exact >= r.ci_low - r.truncation_bound - bound && exact <= r.ci_high + r.truncation_bound + bound;
  std::string out = "<section id=\"simulation\">\n<h2>Simulation</h2>\n<table class=\"kv\">\n";
  out += row("episodes", fmt::format("{} × {} steps, seed {}", r.episodes, r.horizon, seed));
  out += row("mean return", fmt::format("{:.6f} ± {:.6f} (95% interval [{:.6f}, {:.6f}]; horizon bias ≤ {:.2g})", r.mean,
                                        1.96 * r.std_error, r.ci_low, r.ci_high, r.truncation_bound));
  out += row("exact", fmt::format("{:.6f} (bound {:.2g}): <span class=\"{}\">{} the interval</span>", exact, bound,
                                  inside ? "good" : "bad", inside ? "inside" : "OUTSIDE"));
  out += "</table>\n";
  Series ci{"95% interval", "s0", {{r.ci_low, 1}, {r.ci_high, 1}}, true, {"", "mean ± 1.96 s.e."}};
  Series mean{"mean", "s0", {{r.mean, 1}}, false};
  Series ex{"exact", "s1", {{exact, 0.5}}, false, {"exact objective"}};
  Series wide{"+ horizon bias and bound", "s2",
              {{r.ci_low - r.truncation_bound - bound, 1.5}, {r.ci_high + r.truncation_bound + bound, 1.5}}};
  out += plot({ci, mean, ex, wide}, {"exact objective against the simulated interval", "discounted return", "", false, false, {}, {}});
  std::vector<Column> columns;
  for (const ReturnHistogram::Bin& b : r.returns.bins()) columns.push_back({b.low, b.high, static_cast<double>(b.count)});
  if (!columns.empty()) {
    PlotSpec spec{fmt::format("distribution of the {} episodes' returns", r.returns.count()), "discounted return",
                  "episodes", false, false, {},
                  {{exact, "exact " + num(exact), "s1"}, {r.ci_low, "95% interval", "s0"}, {r.ci_high, "", "s0"}}};
    out += fmt::format("<div id=\"simulation-returns\"><p>Each episode's return, counted as the simulation ran in "
                       "equal bins (at most {}: fixed memory), with the exact objective and the 95% interval of the mean.</p>\n",
                       ReturnHistogram::kBins) +
           histogram(columns, spec, "s2") + "</div>\n";
  }
  return out + "</section>\n";
}

}  // namespace
}  // namespace report_detail

std::string render_report(const Model& model, const Solution& solution, const ReportExtras& extras,
                          const ReportOptions& options) {
  using namespace report_detail;
  std::string out =
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
      // Nothing may leave the page: no request, whatever a name in the model contains.
      "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; style-src 'unsafe-inline'; "
      "script-src 'unsafe-inline'; img-src data:\">\n<link rel=\"icon\" href=\"data:,\">\n"
      "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n";
  out += fmt::format("<title>apsolve report: {}</title>\n<style>{}</style>\n</head>\n<body>\n", esc(model.name), kStyle);
  out += fmt::format("<h1>apsolve report: {}</h1>\n<p class=\"note\">{} solution of an FA-MDP with multiple action "
                     "persistences.</p>\n", esc(model.name), esc(solution.method));
  out += answer(solution);
  out += summary(model, extras);
  out += convergence(solution, options);
  out += policy_section(model, solution, options);
  out += step_policy_section(model, solution, options);
  out += chain_section(model, solution, options);
  out += values(model, solution, options);
  if (!extras.compare.is_null()) out += comparison(compare_rows(extras.compare, extras.compare_source));
  if (extras.simulation) out += simulation(solution, *extras.simulation, extras.simulation_seed);
  out += fmt::format("<footer>Written by apsolve {}. Self-contained: every plot is inline SVG; the script only "
                     "filters the policy table.</footer>\n<script>{}</script>\n</body>\n</html>\n",
                     kVersion, kScript);
  return out;
}

void write_report(const Model& model, const Solution& solution, const ReportExtras& extras,
                  const std::filesystem::path& path, const OutputOptions& output, const ReportOptions& options) {
  write_file_atomic(path, render_report(model, solution, extras, options), output);
}

}  // namespace apsolve
