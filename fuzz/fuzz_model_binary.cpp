// libFuzzer harness for the binary container: bytes -> binary_model_from_bytes. InputError and
// ResourceError are its answers to bad input; anything else escaping is a bug and aborts. A
// model that loads must write back to the very same bytes (the writer is deterministic and
// the padding it writes is zero) unless the input's padding was not.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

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
  Model model;
  try {
    model = binary_model_from_bytes(bytes, "input", options);
  } catch (const InputError&) {
    return 0;
  } catch (const ResourceError&) {
    return 0;
  } catch (const std::exception& e) {
    bug("loading", e);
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
