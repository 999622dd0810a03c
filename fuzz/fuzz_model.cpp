// libFuzzer harness for the fa-mdp/1 loader: bytes -> parse_document (JSON, CBOR or
// MessagePack, chosen by APSOLVE_FUZZ_ENCODING at compile time) -> model_from_json, under the
// shared ladder (harness.hpp). A model that loads must survive the writer and load again with
// the same sizes.
#include <cstddef>
#include <cstdint>
#include <string>

#include "apsolve/format.hpp"
#include "harness.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace apsolve;
  constexpr const char* kName = "fuzz_model";
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  const LoadOptions options{fuzz::kMemoryLimit};
  const auto model = fuzz::load_or_refuse(kName, "loading", [&] {
    return model_from_json(parse_document(bytes, APSOLVE_FUZZ_ENCODING, "input"), "input", options);
  });
  if (!model) return 0;
  fuzz::must_not_throw(kName, "writing and reloading", [&] {
    const Model again = model_from_json(model_to_json(*model), "written", options);
    if (again.num_states() != model->num_states() || again.num_actions() != model->num_actions() ||
        again.transitions.nnz() != model->transitions.nnz() || again.reward != model->reward)
      fuzz::fail(kName, "the written model reads back differently");
  });
  return 0;
}
