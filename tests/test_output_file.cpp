// OutputFile: a replaced target changes only at commit, keeps its mode, and a write that is
// abandoned (an exception, the stop flag) leaves the target as it was and no temporary.
#include <sys/stat.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <doctest/doctest.h>

#include "apsolve/errors.hpp"
#include "apsolve/output_file.hpp"
#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

std::size_t entries(const fs::path& dir) {
  std::size_t n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++n;
  return n;
}

}  // namespace

TEST_CASE("output file: the target changes only at commit and keeps its mode") {
  support::TempDir dir("output-file");
  const fs::path target = dir.path / "out.json";
  std::ofstream(target) << "old";
  ::chmod(target.c_str(), 0640);
  {
    apsolve::OutputFile out(target);
    CHECK(out.replaces());
    out.write("new contents");
    CHECK(slurp(target) == "old");
    CHECK(entries(dir.path) == 2);  // the target and the temporary beside it
    out.commit();
  }
  CHECK(slurp(target) == "new contents");
  struct stat st {};
  REQUIRE(::stat(target.c_str(), &st) == 0);
  CHECK((st.st_mode & 07777) == 0640);
  CHECK(entries(dir.path) == 1);
}

TEST_CASE("output file: an abandoned write leaves the target and no temporary") {
  support::TempDir dir("output-file");
  const fs::path target = dir.path / "out.json";
  std::ofstream(target) << "old";
  {
    apsolve::OutputFile out(target);
    out.write(std::string(3 << 20, 'x'));
  }  // no commit: as when an exception unwinds past it
  CHECK(slurp(target) == "old");
  CHECK(entries(dir.path) == 1);

  std::atomic<bool> stop{false};
  apsolve::OutputFile out(target, {&stop});
  out.write("partial");
  stop = true;
  CHECK_THROWS_AS(out.write(std::string(3 << 20, 'y')), apsolve::Interrupted);
  CHECK_THROWS_AS(out.commit(), apsolve::Interrupted);
  CHECK(slurp(target) == "old");
  CHECK(entries(dir.path) == 1);
}

TEST_CASE("output file: names it refuses and names that clash") {
  support::TempDir dir("output-file");
  CHECK_THROWS_WITH_AS(apsolve::OutputFile(dir.path), doctest::Contains("is a directory"),
                       std::runtime_error);
  CHECK_THROWS_AS(apsolve::OutputFile(""), std::runtime_error);
  std::ofstream(dir.path / "a") << "a";
  fs::create_symlink("a", dir.path / "link");
  CHECK(apsolve::output_identity(dir.path / "a") == apsolve::output_identity(dir.path / "link"));
  CHECK(apsolve::output_identity(dir.path / "new") == apsolve::output_identity(dir.path / "." / "new"));
  CHECK(apsolve::output_identity(dir.path / "new") != apsolve::output_identity(dir.path / "a"));
}
