// The generators' one code path into every sink: for each family and several seeds, the file
// a generator streams (model_writer) is byte-identical to write_model of the model make_X
// builds, in every encoding, and for JSON, CBOR and MessagePack also to the whole document
// (write_document(model_to_json)); each loads back to that model. A sink that is abandoned
// leaves nothing, and a generator that emits more or fewer than it announced is caught.
#include <doctest/doctest.h>

#include <fstream>
#include <functional>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "apsolve/format.hpp"
#include "apsolve/generators.hpp"
#include "test_support.hpp"

using namespace apsolve;

namespace {

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

struct Family {
  std::string label;
  std::function<Model()> make;
  std::function<ModelSize()> size;
  std::function<void(ModelSink&)> emit;
};

std::vector<Family> families() {
  std::vector<Family> out;
  out.push_back({"figure1", make_figure1, figure1_size, [](ModelSink& s) { generate_figure1(s); }});
  for (std::uint64_t seed : {1u, 7u, 12345u}) {
    RandomOptions ro;
    ro.states = 37, ro.sizes = {3, 2}, ro.persistence = {1, 2}, ro.successors = 4, ro.seed = seed;
    ro.uniform_initial = seed == 7;
    out.push_back({"random seed " + std::to_string(seed), [ro] { return make_random(ro); },
                   [ro] { return random_size(ro); }, [ro](ModelSink& s) { generate_random(ro, s); }});
  }
  RandomOptions det;  // one successor: deterministic rows
  det.states = 9, det.successors = 1, det.seed = 3;
  out.push_back({"random deterministic", [det] { return make_random(det); },
                 [det] { return random_size(det); }, [det](ModelSink& s) { generate_random(det, s); }});
  RandomOptions one;  // one rule: JSON goes through the document writer
  one.states = 1, one.sizes = {1}, one.persistence = {1}, one.successors = 1;
  out.push_back({"random one rule", [one] { return make_random(one); },
                 [one] { return random_size(one); }, [one](ModelSink& s) { generate_random(one, s); }});
  for (std::uint32_t drawdown : {2u, 4u}) {
    PortfolioOptions po;
    po.drawdown = drawdown;
    out.push_back({"portfolio drawdown " + std::to_string(drawdown), [po] { return make_portfolio(po); },
                   [po] { return portfolio_size(po); }, [po](ModelSink& s) { generate_portfolio(po, s); }});
  }
  RandomOptions wide;  // 65,540 rules: the 32-bit array heads of CBOR and MessagePack
  wide.states = 13108, wide.sizes = {5}, wide.persistence = {1}, wide.successors = 1;
  out.push_back({"random 65540 rules", [wide] { return make_random(wide); },
                 [wide] { return random_size(wide); }, [wide](ModelSink& s) { generate_random(wide, s); }});
  TrafficOptions to{.rows = 1, .cols = 2, .persistence = {2, 3}, .capacity = 2};
  out.push_back({"traffic 1x2", [to] { return make_traffic(to); }, [to] { return traffic_size(to); },
                 [to](ModelSink& s) { generate_traffic(to, s); }});
  return out;
}

}  // namespace

TEST_CASE("streaming writers: every family streams the bytes write_model writes") {
  support::TempDir dir("streaming");
  for (const Family& f : families()) {
    for (const char* ending : {".fab", ".json", ".cbor", ".msgpack"}) {
      CAPTURE(f.label);
      CAPTURE(ending);
      const Model built = f.make();
      const auto whole = dir.path / (std::string("whole") + ending);
      const auto streamed = dir.path / (std::string("streamed") + ending);
      write_model(built, whole);
      {
        const auto writer = model_writer(streamed, f.size());
        f.emit(*writer);
      }
      const std::string a = slurp(whole), b = slurp(streamed);
      CHECK(a.size() > 0);
      CHECK(a == b);
      if (std::string(ending) != ".fab") {
        const auto document = dir.path / (std::string("document") + ending);
        write_document(model_to_json(built), document);
        CHECK(slurp(document) == b);
      }
      const Model back = load_model(streamed);
      CHECK(back.transitions.column() == built.transitions.column());
      CHECK(back.transitions.value() == built.transitions.value());
      CHECK(back.transitions.row_start() == built.transitions.row_start());
      CHECK(back.reward == built.reward);
      CHECK(back.initial == built.initial);
      CHECK(back.states == built.states);
    }
  }
}

// Forwards to a writer, announcing `extra` more entries than follow.
struct Misannounced final : ModelSink {
  ModelSink& out;
  std::int64_t extra;
  Misannounced(ModelSink& o, std::int64_t e) : out(o), extra(e) {}
  void begin(const Model& header, const ModelSize& size) override {
    ModelSize z = size;
    z.nnz = static_cast<std::uint64_t>(static_cast<std::int64_t>(z.nnz) + extra);
    out.begin(header, z);
  }
  void add_row(std::span<const std::uint32_t> c, std::span<const double> v, double r) override {
    out.add_row(c, v, r);
  }
  void end_state() override { out.end_state(); }
  void finish() override { out.finish(); }
};

TEST_CASE("streaming writers: the sizes must match what is emitted; nothing is left on failure") {
  support::TempDir dir("streaming-bad");
  RandomOptions ro;
  ro.states = 20, ro.successors = 3;
  for (const std::int64_t extra : {1, -1}) {
    CAPTURE(extra);
    const auto path = dir.path / "bad.fab";
    const auto writer = model_writer(path, random_size(ro));
    Misannounced lying(*writer, extra);
    CHECK_THROWS_AS(generate_random(ro, lying), std::logic_error);
  }
  // Abandoned before finish(): no file, no temporary.
  {
    const auto writer = model_writer(dir.path / "abandoned.fab", random_size(ro));
    Model header;
    header.initial.assign(20, 0.05);
    writer->begin(header, random_size(ro));
  }
  CHECK(std::filesystem::is_empty(dir.path));
}

TEST_CASE("streaming writers: the in-memory sink builds exactly the model make_X returns") {
  RandomOptions ro;
  ro.states = 50, ro.successors = 5, ro.seed = 99;
  ModelBuilder b;
  emit_model(make_random(ro), b);
  const Model replayed = b.take(), direct = make_random(ro);
  CHECK(replayed.transitions.column() == direct.transitions.column());
  CHECK(replayed.transitions.value() == direct.transitions.value());
  CHECK(replayed.transitions.group_start() == direct.transitions.group_start());
  CHECK(replayed.reward == direct.reward);
  CHECK(binary_model_bytes(replayed) == binary_model_bytes(direct));
}
