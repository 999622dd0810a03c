#include "report.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <stdexcept>

#include "apsolve/format.hpp"

namespace proofs {

void Tally::record_max(const std::string& key, double value) {
  auto [it, inserted] = maxima.try_emplace(key, value);
  if (!inserted) it->second = std::max(it->second, value);
}

void Tally::merge(const Tally& other) {
  checks += other.checks;
  if (violations == 0 && other.violations > 0) first = other.first;
  if (other.worst_margin > worst_margin) worst = other.worst;
  violations += other.violations;
  worst_margin = std::max(worst_margin, other.worst_margin);
  for (const auto& [key, value] : other.counts) counts[key] += value;
  for (const auto& [key, value] : other.maxima) record_max(key, value);
}

double max_abs(std::span<const double> v) {
  double m = 0.0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

double uniform(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * apsolve::uniform_unit(rng);
}

std::string slug(const std::string& name) {
  std::string out;
  for (char ch : name) {
    if (std::isalnum(static_cast<unsigned char>(ch))) out += static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    else if (!out.empty() && out.back() != '-') out += '-';
  }
  while (!out.empty() && out.back() == '-') out.pop_back();
  return out;
}

std::string format_margin(double margin) {
  if (margin == -INFINITY) return "-";  // no check with a margin
  // Right at the limit (tight bounds, exact counts) six digits would print "1" either way.
  if (margin != 1.0 && std::abs(margin - 1.0) < 5e-7)
    return fmt::format("1 {} {:.2g}", margin > 1.0 ? '+' : '-', std::abs(margin - 1.0));
  return fmt::format("{:.6g}", margin);
}

void print_table(std::FILE* out, const std::vector<PropertyResult>& results) {
  std::size_t width = std::string("property").size();
  for (const auto& r : results) width = std::max(width, r.name.size());
  fmt::print(out, "{:<{}} | {:>6} | {:>9} | {:>10} | {}\n", "property", width, "models", "checks", "violations",
             "worst margin");
  fmt::print(out, "{:-<{}}-+-{:-<6}-+-{:-<9}-+-{:-<10}-+-{:-<12}\n", "", width, "", "", "", "");
  for (const auto& r : results)
    fmt::print(out, "{:<{}} | {:>6} | {:>9} | {:>10} | {}\n", r.name, width, r.models, r.tally.checks,
               r.tally.violations, format_margin(r.tally.worst_margin));
}

nlohmann::json report_json(const std::vector<PropertyResult>& results, const RunInfo& info) {
  nlohmann::json doc;
  doc["program"] = "proofs-check";
  doc["seed"] = info.seed;
  doc["random_models"] = info.random_models;
  doc["shipped_models"] = info.shipped_models;
  doc["inject_fault"] = info.inject_fault;
  if (!info.mutant.empty()) doc["mutant"] = info.mutant;
  doc["seconds"] = info.seconds;
  std::uint64_t violations = 0;
  nlohmann::json list = nlohmann::json::array();
  for (const auto& r : results) {
    nlohmann::json p;
    p["name"] = r.name;
    p["statement"] = r.statement;
    p["models"] = r.models;
    p["checks"] = r.tally.checks;
    p["violations"] = r.tally.violations;
    if (r.tally.worst_margin == -INFINITY) p["worst_margin"] = nullptr;
    else if (std::isinf(r.tally.worst_margin)) p["worst_margin"] = "inf";
    else p["worst_margin"] = r.tally.worst_margin;
    p["worst_check"] = r.tally.worst;
    p["first_counterexample"] = r.tally.violations ? nlohmann::json(r.tally.first) : nlohmann::json(nullptr);
    p["counterexample_model"] = r.counterexample_model.empty() ? nlohmann::json(nullptr) : nlohmann::json(r.counterexample_model);
    p["counterexample_file"] = r.counterexample_file.empty() ? nlohmann::json(nullptr) : nlohmann::json(r.counterexample_file);
    p["more_counterexample_files"] = r.more_files;
    p["failing_models"] = nlohmann::json::array();
    for (const auto& f : r.failing)
      p["failing_models"].push_back({{"model", f.label}, {"violations", f.violations}, {"first", f.first}});
    p["counts"] = r.tally.counts;
    p["maxima"] = r.tally.maxima;
    p["seconds"] = r.seconds;
    violations += r.tally.violations;
    list.push_back(std::move(p));
  }
  doc["properties"] = std::move(list);
  doc["violations"] = violations;
  return doc;
}

std::filesystem::path write_counterexample(const ModelCase& c, const PropertyResult& result, const Replay& replay,
                                           const std::filesystem::path& dir, std::uint32_t k) {
  apsolve::Model m = c.model;
  m.name = "proofs-check-counterexample-" + slug(result.name);
  const nlohmann::json record = {{"property", replay.property}, {"label", replay.label},
                                 {"seed", replay.seed},         {"draw_seed", replay.draw_seed},
                                 {"mutant", replay.mutant},     {"inject_fault", replay.inject_fault},
                                 {"violation", replay.violation}, {"model_name", replay.model_name}};
  m.description = fmt::format("proofs-check counterexample for {} ({}). Model: {}. Violation: {}\n{}{}", result.name,
                              result.statement, c.label, replay.violation, kReplayMarker, record.dump());
  std::filesystem::create_directories(dir);
  const std::filesystem::path path = dir / (m.name + (k > 1 ? "-" + std::to_string(k) : "") + ".json");
  apsolve::write_model(m, path);
  return path;
}

Replay read_replay(const std::string& description) {
  const std::size_t at = description.rfind(kReplayMarker);
  if (at == std::string::npos)
    throw std::invalid_argument(std::string("its description has no '") + kReplayMarker + "' record");
  try {
    const auto j = nlohmann::json::parse(description.substr(at + std::string(kReplayMarker).size()));
    Replay r;
    r.property = j.at("property").get<std::string>(), r.label = j.at("label").get<std::string>();
    r.seed = j.at("seed").get<std::uint64_t>(), r.draw_seed = j.at("draw_seed").get<std::uint64_t>();
    r.mutant = j.at("mutant").get<std::string>(), r.inject_fault = j.at("inject_fault").get<bool>();
    r.violation = j.at("violation").get<std::string>(), r.model_name = j.at("model_name").get<std::string>();
    return r;
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(std::string("its replay record is malformed: ") + e.what());
  }
}

}  // namespace proofs
