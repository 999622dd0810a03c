// The fa-mdp/1 model format and the ap-solution/1 result format
// (../shared/contracts/fa-mdp-format.md; docs/formats.md for the extensions).
#pragma once
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "apsolve/model.hpp"
#include "apsolve/model_sink.hpp"
#include "apsolve/output_file.hpp"
#include "apsolve/policy.hpp"

namespace apsolve {

// binary: the fa-mdp/1 binary container (docs/formats.md, "Binary container"); it holds a
// model, not a document, so read_document and write_document refuse it.
enum class Encoding { json, cbor, msgpack, binary };
// By file ending: .cbor, .msgpack (also .mpk), .fab (binary container), anything else JSON.
Encoding encoding_for(const std::filesystem::path& path);

struct LoadOptions {
  std::uint64_t memory_limit = 0;  // 0: default_memory_limit()
  const std::atomic<bool>* stop = nullptr;  // set: a wait for input ends with Interrupted
  bool map_file = true;            // binary container: mmap it (false: plain reads)
};

// Loads an fa-mdp/1 model in any encoding (by the path's ending). Every violation throws InputError(file, JSON Pointer, problem);
// sizes over the documented limits throw ResourceError before any large allocation.
Model load_model(const std::filesystem::path& path, const LoadOptions& options = {});
// Same, from an already parsed document; `file` only names the source in messages.
Model model_from_json(const nlohmann::json& doc, const std::string& file,
                      const LoadOptions& options = {});

// Writes fa-mdp/1 (one rule per (state, action) pair, indices for actions, names for
// states); load_model(write_model(m)) reproduces m exactly.
nlohmann::json model_to_json(const Model& model);
// By the path's ending, the binary container included.
void write_model(const Model& model, const std::filesystem::path& path, const OutputOptions& options = {});
// The same files, written as a generator emits the model (apsolve/model_sink.hpp), for a
// model of the announced `size`: the binary container streams each array to its place in a
// regular file (memory: a 1 MiB buffer per array and the header) and JSON streams rule by
// rule; a FIFO or stdout for the container, a model of one rule, CBOR and MessagePack get
// the model collected in memory first. The file is committed by finish(); a sink destroyed
// before that leaves the target as it was. The bytes equal write_model's for the same model.
std::unique_ptr<ModelSink> model_writer(const std::filesystem::path& path, const ModelSize& size,
                                        const OutputOptions& options = {});

// The binary container: the CSR arrays as they sit in memory, each with its checksum. The
// reader validates everything the JSON reader does (errors name the array and index, e.g.
// /rows/12/entries/2) and never trusts a length it has not checked against the file.
Model load_binary_model(const std::filesystem::path& path, const LoadOptions& options = {});
Model binary_model_from_bytes(std::string_view bytes, const std::string& file,
                              const LoadOptions& options = {});
std::string binary_model_bytes(const Model& model);

// The rows of the states first .. first+count-1 of a model: offsets from 0 (group_start,
// row_start), successors in the model's global state numbering.
struct ModelRows {
  std::uint32_t first = 0, count = 0;
  TransitionMatrix transitions;
  std::vector<double> reward;   // of those rows
  std::vector<double> initial;  // of those states
  std::vector<bool> available;  // of those rows (Model::available; empty: every row)
};

// A binary container read by state range (apsolve-mpi's per-rank slices; docs/formats.md,
// "Reading a range of states"). Opening reads and checks the header, the table and meta;
// read_rows() reads only the range's parts of the arrays and checks them as load_binary_model
// does, with the same pointers and messages. A range cannot verify the whole-array checksums
// nor the initial distribution's sum: check_whole_arrays() does, streaming the arrays through
// one chunk without keeping them (apsolve-mpi: rank 0, while the others read their ranges).
class BinaryModelFile {
public:
  explicit BinaryModelFile(const std::filesystem::path& path, const LoadOptions& options = {});
  // From bytes in memory, which must outlive it; `file` only names them in messages.
  BinaryModelFile(std::string_view bytes, const std::string& file, const LoadOptions& options = {});
  ~BinaryModelFile();
  BinaryModelFile(const BinaryModelFile&) = delete;
  BinaryModelFile& operator=(const BinaryModelFile&) = delete;
  // Everything but the arrays: name, discount, factors, schedule, every state's name.
  const Model& header() const;
  std::uint64_t entries() const;  // the whole model's transition entries
  ModelRows read_rows(std::uint32_t first, std::uint32_t count);
  void check_whole_arrays();

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};
// XXH64 with seed 0, the container's checksum.
std::uint64_t xxh64(const void* data, std::size_t size);

// Everything ap-solution/1 holds (contract keys plus documented extensions).
struct Solution {
  std::string model, method;
  double discount = 0.0;
  std::vector<std::uint32_t> persistence;
  std::uint32_t period = 1;
  bool converged = false;
  double objective = 0.0;
  std::vector<std::string> states;
  std::vector<double> values;
  std::optional<double> error_bound;  // null where the method has none
  PeriodicPolicy policy;
  std::optional<StepPolicy> step_policy;  // a step-bounded property's rules ("step_policy")
  double seconds = 0.0;
  std::uint64_t iterations = 0;
  nlohmann::json extra = nlohmann::json::object();  // more documented keys (statistics, ...)
};

// The whole document as a tree (tests, the fuzz harness); files are written by save_solution
// without one.
nlohmann::json solution_to_json(const Solution& solution, const Model& model);
// Writes ap-solution/1 through OutputFile (atomic for a regular file, in place for a FIFO,
// device or "-"). Every encoding is streamed: the small members as write_document encodes
// them, the per-state arrays (values, state_order, policy, step_policy) member by member with
// the same layout, number text and binary heads, so the bytes equal
// write_document(solution_to_json(...)) and memory stays at the sort of the state names plus a
// 1 MiB buffer. A rule that breaks the model throws std::invalid_argument before anything is
// opened; a .fab path is std::runtime_error (the container holds models only).
void save_solution(const Solution& solution, const Model& model, const std::filesystem::path& path,
                   const OutputOptions& options = {});
// What save_solution holds in memory at most for this path's encoding (the CLI's memory check).
std::uint64_t solution_write_bytes(const Solution& solution, const Model& model,
                                   const std::filesystem::path& path);
// Reads ap-solution/1 and checks it against the model (persistence, period, policy shape).
Solution load_solution(const std::filesystem::path& path, const Model& model,
                       const LoadOptions& options = {});
Solution solution_from_json(const nlohmann::json& doc, const std::string& file,
                            const Model& model);

// A bounded property's decision rules as ap-solution/1's "step_policy" (docs/formats.md:
// layout "step-state-fixed", one entry per step), and back, checked against the model:
// InputError(file, "/step_policy/...", ...) for a missing or malformed rule.
nlohmann::json step_policy_json(const Model& model, const StepPolicy& policy);
StepPolicy step_policy_from_json(const nlohmann::json& step_policy, const Model& model,
                                 const std::string& file);

// Writes bytes through OutputFile (apsolve/output_file.hpp): a regular or missing target is
// replaced atomically, a FIFO, device or "-" (stdout) written in place.
void write_file_atomic(const std::filesystem::path& path, const std::string& bytes,
                       const OutputOptions& options = {});
// Serialises by the path's encoding and writes through OutputFile.
void write_document(const nlohmann::json& doc, const std::filesystem::path& path,
                    const OutputOptions& options = {});
// Reads and parses by the file's encoding; syntax errors throw InputError. The parsed tree's
// memory is counted as it grows: past memory_limit (0: default_memory_limit()) the parse
// stops with ResourceError instead of exhausting memory; so do the raw bytes (a regular file
// is refused from its size before reading). Waits on a FIFO or stdin end with Interrupted
// once `stop` is set. A NUL byte after a JSON document is refused (data after the document).
nlohmann::json read_document(const std::filesystem::path& path, std::uint64_t memory_limit = 0,
                             const std::atomic<bool>* stop = nullptr);
// Same, from bytes already in memory (the fuzz harnesses); `file` only names them in messages.
nlohmann::json parse_document(const std::string& bytes, Encoding encoding, const std::string& file,
                              std::uint64_t memory_limit = 0);

}  // namespace apsolve
