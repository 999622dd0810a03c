#include "checkpoint.hpp"

#include <cmath>
#include <filesystem>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <ATen/CPUGeneratorImpl.h>
#include <fmt/format.h>

namespace apsolve::apac::detail {
namespace {

constexpr std::int64_t kEvalFields = 13;

torch::Tensor evaluations_tensor(const std::vector<EvaluationRecord>& evs, std::int64_t& factors) {
  factors = evs.empty() ? 0 : static_cast<std::int64_t>(evs.front().switch_rates.size());
  auto t = torch::zeros({static_cast<std::int64_t>(evs.size()), kEvalFields + factors},
                        torch::kDouble);
  auto a = t.accessor<double, 2>();
  for (std::size_t i = 0; i < evs.size(); ++i) {
    const auto& e = evs[i];
    const double v[kEvalFields] = {double(e.step), double(e.episodes), e.return_mean,
                                   e.return_std, e.discounted_mean, e.train_return, e.alpha,
                                   e.critic_loss, e.actor_loss, e.log_prob, double(e.updates),
                                   e.seconds,
                                   e.exact_objective.value_or(std::numeric_limits<double>::quiet_NaN())};
    for (std::int64_t j = 0; j < kEvalFields; ++j) a[i][j] = v[j];
    for (std::int64_t k = 0; k < factors; ++k) a[i][kEvalFields + k] = e.switch_rates[k];
  }
  return t;
}

std::vector<EvaluationRecord> evaluations_from(const torch::Tensor& t) {
  std::vector<EvaluationRecord> evs;
  auto a = t.accessor<double, 2>();
  for (std::int64_t i = 0; i < t.size(0); ++i) {
    EvaluationRecord e;
    e.step = static_cast<std::uint64_t>(a[i][0]);
    e.episodes = static_cast<std::uint64_t>(a[i][1]);
    e.return_mean = a[i][2];
    e.return_std = a[i][3];
    e.discounted_mean = a[i][4];
    e.train_return = a[i][5];
    e.alpha = a[i][6];
    e.critic_loss = a[i][7];
    e.actor_loss = a[i][8];
    e.log_prob = a[i][9];
    e.updates = static_cast<std::uint64_t>(a[i][10]);
    e.seconds = a[i][11];
    if (!std::isnan(a[i][12])) e.exact_objective = a[i][12];
    for (std::int64_t k = kEvalFields; k < t.size(1); ++k) e.switch_rates.push_back(a[i][k]);
    evs.push_back(std::move(e));
  }
  return evs;
}

}  // namespace

void IntervalStats::add(const UpdateStats& s) {
  critic_loss += s.critic_loss;
  actor_loss += s.actor_loss;
  alpha += s.alpha;
  log_prob += s.log_prob;
  ++updates;
}

void IntervalStats::fill(EvaluationRecord& e) const {
  const double n = updates > 0 ? static_cast<double>(updates) : 1.0;
  e.critic_loss = critic_loss / n;
  e.actor_loss = actor_loss / n;
  e.alpha = alpha / n;
  e.log_prob = log_prob / n;
  e.updates = updates;
}

void save_checkpoint(const std::string& path, const std::string& key, const Agent& agent,
                     const ReplayBuffer* buffer, const LoopState& state,
                     const std::mt19937_64& rng) {
  torch::serialize::OutputArchive archive;
  archive.write("key", c10::IValue(key));
  {
    torch::serialize::OutputArchive sub;
    agent.save(sub);
    archive.write("agent", sub);
  }
  if (buffer) {
    torch::serialize::OutputArchive sub;
    buffer->save(sub);
    archive.write("buffer", sub);
  }
  std::ostringstream rng_text;
  rng_text << rng;
  archive.write("rng", c10::IValue(rng_text.str()));
  {
    auto gen = at::detail::getDefaultCPUGenerator();
    std::lock_guard<std::mutex> lock(gen.mutex());
    archive.write("torch_rng", gen.get_state());
  }
  archive.write("counters", torch::tensor({static_cast<std::int64_t>(state.step),
                                           static_cast<std::int64_t>(state.episodes),
                                           static_cast<std::int64_t>(state.interval.updates)}));
  archive.write("values", torch::tensor({state.last_return, state.seconds,
                                         state.interval.critic_loss, state.interval.actor_loss,
                                         state.interval.alpha, state.interval.log_prob},
                                        torch::kDouble));
  std::int64_t factors = 0;
  archive.write("evaluations", evaluations_tensor(state.evaluations, factors));
  const std::string tmp = path + ".tmp";
  archive.save_to(tmp);  // throws c10::Error on an I/O failure
  std::filesystem::rename(tmp, path);
}

void load_checkpoint(const std::string& path, const std::string& key, Agent& agent,
                     ReplayBuffer& buffer, LoopState& state, std::mt19937_64& rng) {
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(path);
  } catch (const c10::Error& e) {
    throw std::runtime_error(fmt::format("{}: not a readable checkpoint", path));
  }
  c10::IValue value;
  archive.read("key", value);
  if (value.toStringRef() != key)
    throw std::invalid_argument(fmt::format(
        "{}: checkpoint of another run ({}), expected {}", path, value.toStringRef(), key));
  {
    torch::serialize::InputArchive sub;
    archive.read("agent", sub);
    agent.load(sub);
  }
  if (torch::serialize::InputArchive sub; archive.try_read("buffer", sub)) buffer.load(sub);
  archive.read("rng", value);
  std::istringstream rng_text(value.toStringRef());
  rng_text >> rng;
  // A fresh tensor per read: reading into a defined one keeps its dtype.
  const auto read = [&](const char* name) {
    torch::Tensor t;
    archive.read(name, t);
    return t;
  };
  {
    auto gen = at::detail::getDefaultCPUGenerator();
    std::lock_guard<std::mutex> lock(gen.mutex());
    gen.set_state(read("torch_rng"));
  }
  auto t = read("counters");
  state.step = static_cast<std::uint64_t>(t[0].item<std::int64_t>());
  state.episodes = static_cast<std::uint64_t>(t[1].item<std::int64_t>());
  state.interval.updates = static_cast<std::uint64_t>(t[2].item<std::int64_t>());
  t = read("values");
  state.last_return = t[0].item<double>();
  state.seconds = t[1].item<double>();
  state.interval.critic_loss = t[2].item<double>();
  state.interval.actor_loss = t[3].item<double>();
  state.interval.alpha = t[4].item<double>();
  state.interval.log_prob = t[5].item<double>();
  state.evaluations = evaluations_from(read("evaluations"));
}

}  // namespace apsolve::apac::detail
