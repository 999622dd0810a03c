// Documents: encoding by file ending, read errors, and atomic writes that leave either the
// complete new file or nothing at all.
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <doctest/doctest.h>
#include <unistd.h>

#include "apsolve/errors.hpp"
#include "apsolve/format.hpp"
#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

using TempDir = support::TempDir;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

}  // namespace

TEST_CASE("format: encoding follows the file ending") {
  CHECK(apsolve::encoding_for("a/model.json") == apsolve::Encoding::json);
  CHECK(apsolve::encoding_for("model") == apsolve::Encoding::json);
  CHECK(apsolve::encoding_for("-") == apsolve::Encoding::json);
  CHECK(apsolve::encoding_for("m.cbor") == apsolve::Encoding::cbor);
  CHECK(apsolve::encoding_for("m.CBOR") == apsolve::Encoding::cbor);
  CHECK(apsolve::encoding_for("m.msgpack") == apsolve::Encoding::msgpack);
  CHECK(apsolve::encoding_for("m.mpk") == apsolve::Encoding::msgpack);
  CHECK(apsolve::encoding_for("cbor/m.json") == apsolve::Encoding::json);
}

TEST_CASE("format: atomic writes leave the new file and no temporary") {
  TempDir dir;
  const fs::path target = dir.path / "out.json";
  apsolve::write_file_atomic(target, "first");
  CHECK(slurp(target) == "first");
  apsolve::write_file_atomic(target, std::string(1 << 20, 'x'));  // replaces, not appends
  CHECK(slurp(target) == std::string(1 << 20, 'x'));
  apsolve::write_file_atomic(target, "");
  CHECK(slurp(target).empty());
  CHECK(dir.entries() == std::vector<std::string>{"out.json"});
  const auto perms = fs::status(target).permissions();
  CHECK((perms & fs::perms::owner_read) != fs::perms::none);
  CHECK((perms & fs::perms::owner_write) != fs::perms::none);
}

TEST_CASE("format: a failed atomic write leaves nothing behind") {
  TempDir dir;
  const fs::path missing = dir.path / "no-such-dir" / "out.json";
  CHECK_THROWS_WITH_AS(apsolve::write_file_atomic(missing, "data"),
                       doctest::Contains(missing.string().c_str()), std::runtime_error);
  CHECK(dir.entries().empty());
  // The rename fails onto a non-empty directory: the temporary is removed, the directory kept.
  fs::create_directories(dir.path / "taken" / "inside");
  CHECK_THROWS_AS(apsolve::write_file_atomic(dir.path / "taken", "data"), std::runtime_error);
  CHECK(dir.entries() == std::vector<std::string>{"taken"});
  CHECK(fs::is_directory(dir.path / "taken" / "inside"));
  // write_model / write_document go through the same path.
  apsolve::Model m = apsolve::model_from_json(json::parse(R"({"format": "fa-mdp/1", "discount": 0,
      "states": 1, "factors": [{"values": 1}], "transitions": [{"state": 0, "action": "*",
      "next": {"0": 1}}]})"), "one.json");
  CHECK_THROWS_AS(apsolve::write_model(m, missing), std::runtime_error);
  CHECK(dir.entries() == std::vector<std::string>{"taken"});
}

TEST_CASE("format: read_document errors name the file") {
  TempDir dir;
  const fs::path missing = dir.path / "absent.json";
  try {
    apsolve::read_document(missing);
    FAIL("no error");
  } catch (const apsolve::InputError& e) {
    CHECK(e.file() == missing.string());
    CHECK(std::string(e.what()).find("cannot open the file") != std::string::npos);
  }
  CHECK_THROWS_WITH_AS(apsolve::read_document(dir.path), doctest::Contains("is a directory"),
                       apsolve::InputError);
  std::ofstream(dir.path / "empty.json").close();
  CHECK_THROWS_AS(apsolve::read_document(dir.path / "empty.json"), apsolve::InputError);
  std::ofstream(dir.path / "trailing.json") << "{\"a\": 1} x";
  CHECK_THROWS_WITH_AS(apsolve::read_document(dir.path / "trailing.json"),
                       doctest::Contains("syntax error"), apsolve::InputError);
  std::ofstream(dir.path / "dup.cbor", std::ios::binary) << std::string("\xa2\x61k\x01\x61k\x02", 7);
  try {
    apsolve::read_document(dir.path / "dup.cbor");
    FAIL("no error");
  } catch (const apsolve::InputError& e) {
    CHECK(e.pointer() == "/k");
    CHECK(std::string(e.what()).find("duplicate key") != std::string::npos);
  }
  const json doc = {{"a", {1, 2.5, "x", nullptr, true}}, {"b", {{"c", -3}}}};
  apsolve::write_document(doc, dir.path / "doc.json");
  CHECK(apsolve::read_document(dir.path / "doc.json") == doc);
  apsolve::write_document(doc, dir.path / "doc.msgpack");
  CHECK(apsolve::read_document(dir.path / "doc.msgpack") == doc);
}
