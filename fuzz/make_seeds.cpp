// Writes the seed corpora for the fuzz harnesses: every JSON model file given is copied as is
// into model_json/ and, when it parses, re-encoded into model_cbor/ and model_msgpack/ (so the
// binary harnesses start from the same shapes, bad ones included) and, when it loads, into
// model_binary/; files in another encoding seed their own harness as they are; Figure 1's
// AP-PI solution and a step-bounded property's go into solution_json/, solution_cbor/ and
// solution_msgpack/.
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "apsolve/errors.hpp"
#include "apsolve/format.hpp"
#include "apsolve/generators.hpp"
#include "apsolve/request.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

void put(const fs::path& file, const std::string& bytes) {
  fs::create_directories(file.parent_path());
  std::ofstream(file, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string to_string(const std::vector<std::uint8_t>& v) { return std::string(v.begin(), v.end()); }

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: make_seeds OUT_DIR [MODEL.json ...]\n");
    return 2;
  }
  const fs::path out = argv[1];
  int copied = 0, encoded = 0, binary = 0;
  for (int i = 2; i < argc; ++i) {
    const fs::path in = argv[i];
    std::ifstream f(in, std::ios::binary);
    const std::string bytes(std::istreambuf_iterator<char>(f), {});
    const std::string stem = in.stem().string();
    // Files already in a binary encoding (NaN, binary data, ...) seed their own harness as is.
    if (const auto e = apsolve::encoding_for(in); e != apsolve::Encoding::json) {
      const char* dir = e == apsolve::Encoding::cbor      ? "model_cbor"
                        : e == apsolve::Encoding::msgpack ? "model_msgpack"
                                                          : "model_binary";
      put(out / dir / in.filename(), bytes);
      ++binary;
      continue;
    }
    put(out / "model_json" / (stem + ".json"), bytes);
    ++copied;
    try {
      const json doc = apsolve::parse_document(bytes, apsolve::Encoding::json, in.string());
      put(out / "model_cbor" / (stem + ".cbor"), to_string(json::to_cbor(doc)));
      put(out / "model_msgpack" / (stem + ".msgpack"), to_string(json::to_msgpack(doc)));
      ++encoded;
      const apsolve::Model m = apsolve::model_from_json(doc, in.string());
      put(out / "model_binary" / (stem + ".fab"), apsolve::binary_model_bytes(m));
    } catch (const apsolve::InputError&) {
      // Syntax errors exist only as text, bad models only as documents.
    } catch (const apsolve::ResourceError&) {
      // Nor do models too large to load.
    }
  }
  const apsolve::Model model = apsolve::make_figure1();
  const apsolve::Solution s = apsolve::solve(model, apsolve::Request{}).solution;  // the front door
  const json doc = apsolve::solution_to_json(s, model);
  put(out / "solution_json" / "figure1-ap-pi.json", doc.dump(1));
  put(out / "solution_cbor" / "figure1-ap-pi.cbor", to_string(json::to_cbor(doc)));
  put(out / "solution_msgpack" / "figure1-ap-pi.msgpack", to_string(json::to_msgpack(doc)));
  // A step-bounded property's: a step_policy with its rows.
  apsolve::Request bounded;
  bounded.property = "Rmax=? [ C<=4 ]";
  const json steps = apsolve::solution_to_json(apsolve::solve(model, bounded).solution, model);
  put(out / "solution_json" / "figure1-c4.json", steps.dump(1));
  put(out / "solution_cbor" / "figure1-c4.cbor", to_string(json::to_cbor(steps)));
  put(out / "solution_msgpack" / "figure1-c4.msgpack", to_string(json::to_msgpack(steps)));
  std::printf("make_seeds: %d model seeds as JSON, %d also as CBOR and MessagePack, %d binary "
              "as they are, 2 solutions in each encoding\n", copied, encoded, binary);
  return 0;
}
