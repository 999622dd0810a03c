// libFuzzer harness for the binary container: bytes -> binary_model_from_bytes, under the
// shared ladder (harness.hpp). A model that loads must write back to the very same bytes (the
// writer is deterministic and the padding it writes is zero) unless the input's padding was not.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "apsolve/format.hpp"
#include "harness.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace apsolve;
  constexpr const char* kName = "fuzz_model_binary";
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  const LoadOptions options{fuzz::kMemoryLimit};
  const auto model = fuzz::load_or_refuse(kName, "loading", [&] { return binary_model_from_bytes(bytes, "input", options); });
  if (!model) return 0;
  fuzz::must_not_throw(kName, "writing and reloading", [&] {
    const std::string written = binary_model_bytes(*model);
    const Model again = binary_model_from_bytes(written, "written", options);
    if (binary_model_bytes(again) != written || again.reward != model->reward ||
        again.transitions.column != model->transitions.column)
      fuzz::fail(kName, "the written model reads back differently");
  });
  return 0;
}
