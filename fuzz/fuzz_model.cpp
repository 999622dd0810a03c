// libFuzzer harness for the fa-mdp/1 loader: bytes -> parse_document (JSON, CBOR or
// MessagePack, chosen by APSOLVE_FUZZ_ENCODING at compile time) -> model_from_json.
// InputError and ResourceError are the loader's answers to bad input; anything else escaping
// (a nlohmann type_error, std::length_error, ...) is a bug and aborts. A model that loads must
// survive the writer and load again with the same sizes.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "apsolve/errors.hpp"
#include "apsolve/format.hpp"

namespace {

// Small enough that one input never takes long; big enough for every seed.
constexpr std::uint64_t kFuzzMemoryLimit = 64ull << 20;

[[noreturn]] void bug(const char* stage, const std::exception& e) {
  std::fprintf(stderr, "fuzz_model: unexpected exception in %s: %s\n", stage, e.what());
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace apsolve;
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  const LoadOptions options{kFuzzMemoryLimit};
  Model model;
  try {
    model = model_from_json(parse_document(bytes, APSOLVE_FUZZ_ENCODING, "input"), "input", options);
  } catch (const InputError&) {
    return 0;
  } catch (const ResourceError&) {
    return 0;
  } catch (const std::exception& e) {
    bug("loading", e);
  }
  try {
    const Model again = model_from_json(model_to_json(model), "written", options);
    if (again.num_states() != model.num_states() || again.num_actions() != model.num_actions() ||
        again.transitions.nnz() != model.transitions.nnz() || again.reward != model.reward) {
      std::fprintf(stderr, "fuzz_model: the written model reads back differently\n");
      std::abort();
    }
  } catch (const std::exception& e) {
    bug("writing and reloading", e);
  }
  return 0;
}
