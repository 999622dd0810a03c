// A model emitted front to back (docs/generators.md, "Streaming"): first everything but the
// rows, then the |A| rows of each state in order. The generators emit into a sink; the sinks
// are the in-memory ModelBuilder (make_random and friends) and the streaming writers of
// apsolve/format.hpp (model_writer), so that apgen never holds the model.
#pragma once
#include <cstdint>
#include <span>

#include "apsolve/model.hpp"

namespace apsolve {

// Exact sizes of a model before it is built, and the memory the Model will hold.
struct ModelSize {
  std::uint64_t states = 0, actions = 0, pairs = 0, nnz = 0;
  bool masked = false;           // some row will be unavailable (an empty row, Model::available)
  std::uint64_t name_bytes = 0;  // heap held by state names beyond the std::string objects
  std::uint64_t bytes() const;   // transitions + reward + initial + state names (saturating)
};

class ModelSink {
public:
  virtual ~ModelSink() = default;
  // Only `header`'s name, description, discount, factors, schedule, initial and states are
  // read (its transitions and rewards are not). Empty `states` means the names "0".."n-1" for size.states
  // states (not materialised). `size` holds the exact counts that follow.
  virtual void begin(const Model& header, const ModelSize& size) = 0;
  // One (s,a) row, actions in index order: distinct successors sorted by column. A row without
  // successors (reward 0) is an unavailable pair (Model::available, fa-mdp/1's "next": null).
  virtual void add_row(std::span<const std::uint32_t> column, std::span<const double> value,
                       double reward) = 0;
  virtual void end_state() = 0;
  virtual void finish() = 0;  // after the last state; a writer commits its file here
};

// Collects the emitted model in memory.
class ModelBuilder final : public ModelSink {
public:
  void begin(const Model& header, const ModelSize& size) override;
  void add_row(std::span<const std::uint32_t> column, std::span<const double> value,
               double reward) override;
  void end_state() override;
  void finish() override;
  Model take() { return std::move(model_); }

private:
  Model model_;
  TransitionBuilder builder_;
  std::uint64_t pairs_ = 0;
};

// Emits an in-memory model into `sink` (the writers' path for a Model).
void emit_model(const Model& model, ModelSink& sink);
// The sizes of an in-memory model, as a generator would announce them.
ModelSize model_size(const Model& model);

}  // namespace apsolve
