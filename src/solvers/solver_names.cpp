// The names of evaluation methods and solve statuses, as the CLI and the result files spell them.
#include "apsolve/solvers.hpp"

namespace apsolve {

const char* to_string(Evaluation e) {
  switch (e) {
    case Evaluation::automatic: return "auto";
    case Evaluation::sweeps: return "sweeps";
    case Evaluation::direct: return "direct";
    case Evaluation::krylov: return "krylov";
  }
  return "?";
}

std::optional<Evaluation> parse_evaluation(const std::string& name) {
  if (name == "auto") return Evaluation::automatic;
  if (name == "sweeps") return Evaluation::sweeps;
  if (name == "direct") return Evaluation::direct;
  if (name == "krylov") return Evaluation::krylov;
  return std::nullopt;
}

const char* to_string(Status s) {
  switch (s) {
    case Status::converged: return "converged";
    case Status::iteration_limit: return "iteration limit reached";
    case Status::sweep_limit: return "evaluation sweep limit reached";
    case Status::interrupted: return "interrupted";
    case Status::precision_limit: return "tolerance below certifiable precision";
  }
  return "?";
}

const char* to_string(ToleranceKind k) { return k == ToleranceKind::relative ? "relative" : "absolute"; }

double allowed_width(ToleranceKind kind, double tolerance, double lo, double hi) {
  if (kind == ToleranceKind::absolute) return tolerance;
  if (lo > 0.0) return tolerance * lo;
  if (hi < 0.0) return tolerance * -hi;
  return 0.0;  // the enclosure holds 0: no relative width but none
}

}  // namespace apsolve
