// Coverage of the random family, by model index i (independent cycles, so that small counts
// already mix them):
//   persistence  i mod 8: (1) (2) (3) (2,3) (2,4) (1,2,3) (2,2) (3,2,1)
//                — coprime and non-coprime, L from 1 to 6, one to three factors;
//   discount     i mod 3: 0.05, 0.6, 0.99 (near 0, middle, near 1);
//   successors   1 (deterministic) when i mod 7 is 0 or 4, else 2 or 3 (stochastic);
//   states       2..8; "tiny" models (i mod 5 == 2) have 2-3 states and binary factors,
//                so that Corollary 2's enumeration of all policies stays under its cap;
//   values       2 or 3 per factor; rewards in [0,1] or [-1,1]; initial state 0 or uniform;
//   twist        i mod 11, applied to the model make_random builds (kept when shrinking):
//                0 none, 1 an absorbing state, 2 exact ties (factor 0's values 0 and 1 act
//                alike), 3 zero and tiny (1e-12) probabilities, 4 rows of different lengths,
//                5 large and negative rewards (|R| up to 5e3), 6 an unreachable state,
//                7 gamma = 0, 8 gamma = 0.999 (on small models), 9 factors with 1 and 4
//                values, 10 four factors with c = (1,2,3,4), L = 12 (on small models).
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

namespace {
const char* const kTwistName[] = {"",         " absorbing", " ties",   " zero-probs", " ragged-rows", " large-rewards",
                                  " unreachable", " gamma=0", "",      "",            ""};

// The model classes of twists 1-7 (8-10 are options). Rows stay stochastic and sorted.
void apply_twist(apsolve::Model& m, std::uint32_t twist) {
  auto& P = m.transitions;
  const std::uint32_t S = m.num_states(), A = m.num_actions(), last = S - 1;
  // Rebuild the rows from (column, value) lists; fn edits the list of row r.
  auto rebuild = [&](auto&& fn) {
    apsolve::TransitionBuilder b;
    for (std::uint32_t s = 0; s < S; ++s) {
      for (std::uint32_t a = 0; a < A; ++a) {
        const std::uint64_t r = std::uint64_t{s} * A + a;
        std::vector<std::pair<std::uint32_t, double>> row;
        for (std::uint64_t j = P.row_start()[r]; j < P.row_start()[r + 1]; ++j) row.push_back({P.column()[j], P.value()[j]});
        fn(s, a, row);
        std::sort(row.begin(), row.end());
        for (const auto& [col, p] : row) b.add_entry(col, p);
        b.end_row();
      }
      b.end_state();
    }
    P = b.finish();
  };
  switch (twist) {
    case 1:  // the last state is absorbing with reward 0
      rebuild([&](std::uint32_t s, std::uint32_t, auto& row) { if (s == last) row.assign(1, {last, 1.0}); });
      for (std::uint32_t a = 0; a < A; ++a) m.reward[std::uint64_t{last} * A + a] = 0.0;
      break;
    case 2: {  // factor 0's value 1 behaves exactly like value 0: exact ties in every state
      const std::uint32_t stride = A / m.schedule.sizes()[0];
      std::vector<std::vector<std::pair<std::uint32_t, double>>> copy(std::uint64_t{S} * A);
      rebuild([&](std::uint32_t s, std::uint32_t a, auto& row) {
        const std::uint64_t r = std::uint64_t{s} * A + a;
        if (a / stride == 1) row = copy[r - stride], m.reward[r] = m.reward[r - stride];
        copy[r] = row;
      });
      break;
    }
    case 3:  // the first successor gets probability 0 (kept in the row), a third one 1e-12
      rebuild([&](std::uint32_t, std::uint32_t, auto& row) {
        if (row.size() < 2) return;
        row[1].second += row[0].second, row[0].second = 0.0;
        if (row.size() >= 3) row[1].second += row[2].second - 1e-12, row[2].second = 1e-12;
      });
      break;
    case 4:  // every other row is deterministic (its first successor), the rest keep theirs
      rebuild([&](std::uint32_t s, std::uint32_t a, auto& row) { if ((s + a) % 2) row.assign(1, {row[0].first, 1.0}); });
      break;
    case 5:
      for (double& r : m.reward) r = 5e3 * r - 1e3;
      break;
    case 6:  // nothing leads to the last state (its mass goes to state 0), and it is not initial
      if (S < 2) break;
      rebuild([&](std::uint32_t, std::uint32_t, auto& row) {
        double moved = 0.0;
        std::erase_if(row, [&](const auto& e) { return e.first == last ? (moved += e.second, true) : false; });
        if (moved == 0.0) return;
        auto it = std::find_if(row.begin(), row.end(), [](const auto& e) { return e.first == 0; });
        if (it == row.end()) row.push_back({0, moved});
        else it->second += moved;
      });
      std::fill(m.initial.begin(), m.initial.end(), 0.0);
      m.initial[0] = 1.0;
      break;
    case 7:
      m.discount = 0.0;
      break;
    default:
      break;
  }
}
}  // namespace

ModelCase make_case(const apsolve::RandomOptions& o, const std::string& prefix, std::uint32_t twist) {
  ModelCase c;
  const std::string tag = kTwistName[twist];
  const bool tagged = prefix.size() >= tag.size() && prefix.compare(prefix.size() - tag.size(), tag.size(), tag) == 0;
  c.label = prefix + (tagged ? "" : tag) + " (" + describe(o) + ")";
  c.recipe = o;
  c.twist = twist;
  c.model = apsolve::make_random(o);
  apply_twist(c.model, twist);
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
    const std::uint32_t twist = i % 11;
    if (twist == 8) o.discount = 0.999, o.states = std::min(o.states, 3u), o.sizes.assign(o.sizes.size(), 2);
    if (twist == 9) o.sizes = {4, 1}, o.persistence = {2, 3};
    if (twist == 10) o.sizes = {2, 2, 2, 2}, o.persistence = {1, 2, 3, 4}, o.states = std::min(o.states, 3u);
    out.push_back(make_case(o, fmt::format("random #{}", i), twist));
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
                 std::uint64_t draw_seed, std::uint32_t* tries) {
  ModelCase best = failing;
  if (!best.recipe) {
    std::uint32_t count = 0;
    best = shrink_model(best, violates, draw_seed, count);
    if (tries) *tries = count;
    return best;
  }
  const std::string prefix = "shrunk from " + failing.label.substr(0, failing.label.find(" ("));
  std::uint32_t count = 0;
  auto attempt = [&](const apsolve::RandomOptions& o) {
    ++count;
    ModelCase c = make_case(o, prefix, failing.twist);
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
  best = shrink_model(best, violates, draw_seed, count);
  if (tries) *tries = count;
  return best;
}

}  // namespace proofs
