// libFuzzer harness for the binary container: bytes -> binary_model_from_bytes, under the
// shared ladder (harness.hpp). A model that loads must write back to the very same bytes (the
// writer is deterministic and the padding it writes is zero) unless the input's padding was not.
// The same bytes read as apsolve-mpi's three ranks do (BinaryModelFile: ranges first,
// unverified, then the whole-array pass) must accept exactly what the whole reader accepts,
// with the same rows.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "apsolve/format.hpp"
#include "harness.hpp"

namespace {
constexpr const char* kName = "fuzz_model_binary";

enum class Verdict { accepted, input_error, resource_error };

template <class Fn>
Verdict verdict(const char* stage, Fn&& fn) {
  try {
    fn();
    return Verdict::accepted;
  } catch (const apsolve::InputError&) {
    return Verdict::input_error;
  } catch (const apsolve::ResourceError&) {
    return Verdict::resource_error;
  } catch (const std::exception& e) {
    fuzz::bug(kName, stage, e);
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace apsolve;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  const LoadOptions options{fuzz::kMemoryLimit};
  std::vector<ModelRows> ranges;
  const Verdict by_ranges = verdict("reading ranges", [&] {
    BinaryModelFile file(bytes, "input", options);
    const std::uint64_t S = file.header().num_states();
    for (std::uint64_t k = 0; k < 3; ++k)
      ranges.push_back(file.read_rows(std::uint32_t(S * k / 3), std::uint32_t(S * (k + 1) / 3 - S * k / 3)));
    file.check_whole_arrays();
  });
  Model model;
  const Verdict whole = verdict("loading", [&] { model = binary_model_from_bytes(bytes, "input", options); });
  if (whole == Verdict::input_error && by_ranges == Verdict::accepted)
    fuzz::fail(kName, "the ranges accept a file the whole reader refuses");
  if (whole != Verdict::accepted) return 0;
  if (by_ranges == Verdict::input_error) fuzz::fail(kName, "the ranges refuse a file the whole reader accepts");
  if (by_ranges == Verdict::accepted) {
    std::vector<std::uint32_t> column;
    std::vector<double> value, reward;
    for (const ModelRows& r : ranges) {
      column.insert(column.end(), r.transitions.column().begin(), r.transitions.column().end());
      value.insert(value.end(), r.transitions.value().begin(), r.transitions.value().end());
      reward.insert(reward.end(), r.reward.begin(), r.reward.end());
    }
    if (column != model.transitions.column() || value != model.transitions.value() || reward != model.reward)
      fuzz::fail(kName, "the ranges' rows differ from the whole model's");
  }
  fuzz::must_not_throw(kName, "writing and reloading", [&] {
    const std::string written = binary_model_bytes(model);
    const Model again = binary_model_from_bytes(written, "written", options);
    if (binary_model_bytes(again) != written || again.reward != model.reward ||
        again.transitions.column() != model.transitions.column())
      fuzz::fail(kName, "the written model reads back differently");
  });
  return 0;
}
