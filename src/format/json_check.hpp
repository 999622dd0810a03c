// Internal to src/format: lazily rendered JSON Pointers and typed accessors shared by the
// fa-mdp/1 and ap-solution/1 readers. Every wrong type or value becomes an InputError.
#pragma once
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <initializer_list>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <unordered_map>

#include <nlohmann/json.hpp>

namespace apsolve::format_detail {

using nlohmann::json;

// A JSON Pointer kept as a chain of frames on the caller's stack and rendered only when an
// error is thrown, so the per-rule hot path allocates nothing. A child must not outlive its
// parent, and a key must outlive the Ptr (literals and keys of the parsed document do).
class Ptr {
public:
  Ptr() = default;
  Ptr(const Ptr& parent, std::string_view key) : parent_(&parent), key_(key), kind_(Kind::key) {}
  Ptr(const Ptr& parent, std::uint64_t index)
      : parent_(&parent), index_(index), kind_(Kind::index) {}
  std::string str() const;

private:
  enum class Kind { root, key, index };
  const Ptr* parent_ = nullptr;
  std::string_view key_;
  std::uint64_t index_ = 0;
  Kind kind_ = Kind::root;
};

// "the string \"abc\"", "the number 2.5", "a list", ... for messages.
std::string describe(const json& value);
// A name quoted for messages (long names are shortened).
std::string quote(std::string_view name);
// The value of an integer JSON value when it is non-negative (msgpack stores small positive
// integers as signed), nullopt when negative. Precondition: value.is_number_integer().
std::optional<std::uint64_t> non_negative(const json& value);

class Checker {
public:
  explicit Checker(std::string file) : file_(std::move(file)) {}
  const std::string& file() const { return file_; }

  [[noreturn]] void fail(const Ptr& at, const std::string& problem) const;

  const json* find(const json& object, std::string_view key) const;
  // Fails with "required key is missing" at the member's own pointer.
  const json& need(const json& object, std::string_view key, const Ptr& object_at) const;
  // Rejects members not in `keys` (typos such as "rewards" would otherwise be ignored).
  void only_keys(const json& object, const Ptr& at, std::initializer_list<std::string_view> keys,
                 std::string_view what) const;

  void object(const json& value, const Ptr& at, std::string_view what) const;
  const json::array_t& list(const json& value, const Ptr& at, std::string_view what) const;
  const std::string& string(const json& value, const Ptr& at, std::string_view what) const;
  bool boolean(const json& value, const Ptr& at, std::string_view what) const;
  double finite(const json& value, const Ptr& at, std::string_view what) const;
  // An integer in [min, max]; `what` names it in the message.
  std::uint64_t integer(const json& value, const Ptr& at, std::string_view what,
                        std::uint64_t min, std::uint64_t max) const;

private:
  std::string file_;
};

// Name -> index for states or factor values. A count-form list ("0".."n-1") is resolved by
// parsing the decimal, so "states": 10^8 builds no hash table.
class NameIndex {
public:
  static NameIndex counted(std::uint64_t n);
  // The view must outlive the index. Returns the earlier index when the name is taken.
  std::optional<std::uint32_t> add(std::string_view name, std::uint32_t index);
  std::optional<std::uint32_t> find(std::string_view name) const;
  void reserve(std::uint64_t n) { map_.reserve(n); }

private:
  bool counted_ = false;
  std::uint64_t count_ = 0;
  std::unordered_map<std::string_view, std::uint32_t> map_;
};

// The JSON text write_document writes: a container that fits in 100 columns on one line, the
// members of others one per line, `indent` spaces in.
void write_text(const json& j, std::size_t indent, std::string& out);

// Containers whose elements the parser hands over as soon as each is complete and then drops
// (their bytes no longer count against the memory limit): fa-mdp/1's rules, ap-solution/1's
// per-state members. `container` is asked at each array or object that opens outside a
// streamed one, with its JSON Pointer: a tag streams its elements, nullopt keeps it whole.
// `element` receives the document parsed so far, the container's tag, the element and its
// index (its key, for an object's member); false: it and every later element of that
// container stay in the document. Keys of a streamed object are not checked for duplicates.
struct ElementStream {
  std::function<std::optional<std::uint64_t>(const std::string& pointer, bool array)> container;
  std::function<bool(const json& root, std::uint64_t tag, json& element, std::uint64_t index,
                     const std::string& key)> element;
  // A regular file larger than the memory limit is refused from its size, unread (solutions:
  // as when they were read whole; a model's text may outgrow the limit its arrays fit in).
  bool refuse_over_limit = false;
  // Optional: an element of a streamed array that is a list of unsigned integers (a policy
  // row) comes here as its values, with the container's tag and its index, instead of being
  // built as a tree for `element`; it is always taken. A list holding anything else goes to
  // `element` as a tree.
  std::function<void(std::uint64_t tag, std::span<const std::uint64_t> row, std::uint64_t index)> row;
};
// read_document, streaming from the file (or standard input) into `root`, any encoding.
// A set stop flag ends a wait for input with Interrupted.
void stream_document(const std::filesystem::path& path, std::uint64_t memory_limit, json& root,
                     const ElementStream& stream, const std::atomic<bool>* stop = nullptr);

}  // namespace apsolve::format_detail
