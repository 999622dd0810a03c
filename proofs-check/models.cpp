// Coverage of the random family, by model index i (independent cycles, so that small counts
// already mix them):
//   persistence  i mod 8: (1) (2) (3) (2,3) (2,4) (1,2,3) (2,2) (3,2,1)
//                — coprime and non-coprime, L from 1 to 6, one to three factors;
//   discount     i mod 3: 0.05, 0.6, 0.99 (near 0, middle, near 1);
//   successors   1 (deterministic) when i mod 7 is 0 or 4, else 2 or 3 (stochastic);
//   states       2..8; "tiny" models (i mod 5 == 2) have 2-3 states and binary factors,
//                so that Corollary 2's enumeration of all policies stays under its cap;
//   values       2 or 3 per factor; rewards in [0,1] or [-1,1]; initial state 0 or uniform.
#include "models.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <random>

#include "apsolve/format.hpp"

namespace proofs {

namespace {
const std::vector<std::vector<std::uint32_t>> kPersistence{{1},       {2},    {3},    {2, 3},
                                                           {2, 4},    {1, 2, 3}, {2, 2}, {3, 2, 1}};
const double kDiscount[] = {0.05, 0.6, 0.99};
}  // namespace

std::string describe(const apsolve::RandomOptions& o) {
  return fmt::format("S={} n=({}) c=({}) succ={} gamma={} rewards [{},{}] seed={}", o.states,
                     fmt::join(o.sizes, ","), fmt::join(o.persistence, ","),
                     std::min(o.successors, o.states), o.discount, o.reward_min, o.reward_max, o.seed);
}

ModelCase make_case(const apsolve::RandomOptions& o, const std::string& prefix) {
  ModelCase c;
  c.label = prefix + " (" + describe(o) + ")";
  c.recipe = o;
  c.model = apsolve::make_random(o);
  return c;
}

std::vector<ModelCase> random_family(std::uint64_t seed, std::uint32_t count) {
  std::vector<ModelCase> out;
  for (std::uint32_t i = 0; i < count; ++i) {
    std::seed_seq seq{std::uint32_t(seed), std::uint32_t(seed >> 32), i};
    std::mt19937_64 rng(seq);
    auto below = [&](std::uint64_t n) { return static_cast<std::uint32_t>(apsolve::uniform_below(rng, n)); };
    apsolve::RandomOptions o;
    const bool tiny = i % 5 == 2;
    o.persistence = kPersistence[i % kPersistence.size()];
    o.discount = kDiscount[i % 3];
    o.states = tiny ? 2 + below(2) : 2 + below(7);
    o.sizes.clear();
    for (std::size_t k = 0; k < o.persistence.size(); ++k) o.sizes.push_back(tiny ? 2 : 2 + below(2));
    o.successors = (i % 7 == 0 || i % 7 == 4) ? 1 : 2 + below(2);
    o.reward_min = below(2) ? -1.0 : 0.0;
    o.reward_max = 1.0;
    o.uniform_initial = below(2) == 1;
    o.seed = rng();
    out.push_back(make_case(o, fmt::format("random #{}", i)));
  }
  return out;
}

std::vector<ModelCase> parallel_models(std::uint64_t seed) {
  std::vector<ModelCase> out;
  for (const auto& c : std::vector<std::vector<std::uint32_t>>{{1, 2}, {1, 1}}) {
    apsolve::RandomOptions o;
    o.states = 1200, o.sizes = {2, 2}, o.persistence = c, o.successors = 7, o.discount = 0.8;
    o.reward_min = -1.0, o.uniform_initial = true, o.seed = seed * 1000003 + out.size();
    out.push_back(make_case(o, fmt::format("parallel #{}", out.size())));
  }
  return out;
}

std::vector<ModelCase> shipped_models(const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.is_regular_file() && e.path().extension() == ".json") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  std::vector<ModelCase> out;
  for (const auto& f : files) {
    ModelCase c;
    c.model = apsolve::load_model(f);
    c.label = "shipped " + f.filename().string();
    out.push_back(std::move(c));
  }
  return out;
}

ModelCase shrink(const ModelCase& failing, const std::function<bool(const ModelCase&)>& violates,
                 std::uint32_t* tries) {
  ModelCase best = failing;
  if (!best.recipe) return best;
  const std::string prefix = "shrunk from " + failing.label.substr(0, failing.label.find(" ("));
  std::uint32_t count = 0;
  auto attempt = [&](const apsolve::RandomOptions& o) {
    ++count;
    ModelCase c = make_case(o, prefix);
    if (!violates(c)) return false;
    best = std::move(c);
    return true;
  };
  // Fewer states: the smallest count that still fails.
  for (std::uint32_t s = 1; s < best.recipe->states; ++s) {
    apsolve::RandomOptions o = *best.recipe;
    o.states = s;
    if (attempt(o)) break;
  }
  // Fewer factors: drop one at a time while some drop still fails.
  for (bool again = true; again && best.recipe->sizes.size() > 1;) {
    again = false;
    for (std::size_t k = 0; k < best.recipe->sizes.size() && !again; ++k) {
      apsolve::RandomOptions o = *best.recipe;
      o.sizes.erase(o.sizes.begin() + static_cast<std::ptrdiff_t>(k));
      o.persistence.erase(o.persistence.begin() + static_cast<std::ptrdiff_t>(k));
      again = attempt(o);
    }
  }
  // Fewer values per factor, down to 2 (a one-valued factor is no choice at all).
  for (bool again = true; again;) {
    again = false;
    for (std::size_t k = 0; k < best.recipe->sizes.size() && !again; ++k) {
      if (best.recipe->sizes[k] <= 2) continue;
      apsolve::RandomOptions o = *best.recipe;
      --o.sizes[k];
      again = attempt(o);
    }
  }
  // Fewer successors: a deterministic counterexample is the easiest to read.
  for (std::uint32_t k = 1; k < std::min(best.recipe->successors, best.recipe->states); ++k) {
    apsolve::RandomOptions o = *best.recipe;
    o.successors = k;
    if (attempt(o)) break;
  }
  if (tries) *tries = count;
  return best;
}

}  // namespace proofs
