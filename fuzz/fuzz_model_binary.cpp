// libFuzzer harness for the binary container: bytes -> binary_model_from_bytes. InputError and
// ResourceError are its answers to bad input; anything else escaping is a bug and aborts. A
// model that loads must write back to the very same bytes (the writer is deterministic and
// the padding it writes is zero) unless the input's padding was not. The same bytes read as
// apsolve-mpi's three ranks do (BinaryModelFile: ranges first, unverified, then the whole-array
// pass) must accept exactly what the whole reader accepts, with the same rows.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <vector>

#include "apsolve/errors.hpp"
#include "apsolve/format.hpp"

namespace {
constexpr std::uint64_t kFuzzMemoryLimit = 64ull << 20;

[[noreturn]] void bug(const char* stage, const std::exception& e) {
  std::fprintf(stderr, "fuzz_model_binary: unexpected exception in %s: %s\n", stage, e.what());
  std::abort();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace apsolve;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  const LoadOptions options{kFuzzMemoryLimit};
  std::vector<ModelRows> ranges;
  bool ranges_ok = false, ranges_input_error = false;
  try {
    BinaryModelFile file(bytes, "input", options);
    const std::uint64_t S = file.header().num_states();
    for (std::uint64_t k = 0; k < 3; ++k)
      ranges.push_back(file.read_rows(std::uint32_t(S * k / 3), std::uint32_t(S * (k + 1) / 3 - S * k / 3)));
    file.check_whole_arrays();
    ranges_ok = true;
  } catch (const InputError&) {
    ranges_input_error = true;
  } catch (const ResourceError&) {
  } catch (const std::exception& e) {
    bug("reading ranges", e);
  }
  Model model;
  try {
    model = binary_model_from_bytes(bytes, "input", options);
  } catch (const InputError&) {
    if (ranges_ok) {
      std::fprintf(stderr, "fuzz_model_binary: the ranges accept a file the whole reader refuses\n");
      std::abort();
    }
    return 0;
  } catch (const ResourceError&) {
    return 0;
  } catch (const std::exception& e) {
    bug("loading", e);
  }
  if (ranges_input_error) {
    std::fprintf(stderr, "fuzz_model_binary: the ranges refuse a file the whole reader accepts\n");
    std::abort();
  }
  if (ranges_ok) {
    std::vector<std::uint32_t> column;
    std::vector<double> value, reward;
    for (const ModelRows& r : ranges) {
      column.insert(column.end(), r.transitions.column.begin(), r.transitions.column.end());
      value.insert(value.end(), r.transitions.value.begin(), r.transitions.value.end());
      reward.insert(reward.end(), r.reward.begin(), r.reward.end());
    }
    if (column != model.transitions.column || value != model.transitions.value || reward != model.reward) {
      std::fprintf(stderr, "fuzz_model_binary: the ranges' rows differ from the whole model's\n");
      std::abort();
    }
  }
  try {
    const std::string written = binary_model_bytes(model);
    const Model again = binary_model_from_bytes(written, "written", options);
    if (binary_model_bytes(again) != written || again.reward != model.reward ||
        again.transitions.column != model.transitions.column) {
      std::fprintf(stderr, "fuzz_model_binary: the written model reads back differently\n");
      std::abort();
    }
  } catch (const std::exception& e) {
    bug("writing and reloading", e);
  }
  return 0;
}
