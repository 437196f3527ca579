// capsim/io/state.hpp -- the archive every module saves its state into and restores it from.
//
// A module's state is a sequence of named, typed arrays ("records"), grouped into sections (one
// per module instance). StateWriter appends records; StateReader reads them back in the same
// order and checks each one: the name, the element type and (for fixed-size arrays) the count
// must match what the module asks for, so a checkpoint from a different scene or a different
// version of a module is refused with a message naming the record, never misread.
//
// Byte layout of a record (little-endian, the only byte order capsim runs on):
//   u8 type | u16 name length | name bytes | u64 element count | count * sizeof(element) bytes
// A section is a record of type `section` with count 0. The reader validates every length
// against the bytes that are left before it allocates anything, so a hostile file cannot make
// it allocate more than the file's own size.
#pragma once

#include <capsim/core/error.hpp>

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace capsim {

/// A checkpoint (or any state archive) that cannot be used: truncated, corrupted, written by
/// another format version or for another scene, or not matching what a module expects.
class CheckpointError : public Error {
public:
  using Error::Error;
};

enum class StateType : std::uint8_t {
  section = 0,
  f64 = 1,
  i64 = 2,
  u64 = 3,
  i32 = 4,
  u32 = 5,
  i8 = 6,
  u8 = 7
};
const char* to_string(StateType t);

template <class T>
constexpr StateType state_type_of() {
  using U = std::remove_cv_t<T>;
  if constexpr (std::is_same_v<U, double>)
    return StateType::f64;
  else if constexpr (std::is_same_v<U, std::int64_t>)
    return StateType::i64;
  else if constexpr (std::is_same_v<U, std::uint64_t>)
    return StateType::u64;
  else if constexpr (std::is_same_v<U, std::int32_t>)
    return StateType::i32;
  else if constexpr (std::is_same_v<U, std::uint32_t>)
    return StateType::u32;
  else if constexpr (std::is_same_v<U, std::int8_t>)
    return StateType::i8;
  else if constexpr (std::is_same_v<U, std::uint8_t>)
    return StateType::u8;
  else
    static_assert(sizeof(U) == 0, "unsupported state element type");
}

class StateWriter {
public:
  /// Starts a section (a module instance: "fluid", "body:capsule", ...).
  void section(std::string_view name);
  template <class T>
  void put(std::string_view name, std::span<const T> values) {
    record(name, state_type_of<T>(), values.data(), values.size(), sizeof(T));
  }
  template <class T>
  void put(std::string_view name, const std::vector<T>& values) {
    put(name, std::span<const T>(values));
  }
  template <class T>
  void put_value(std::string_view name, T value) {
    put(name, std::span<const T>(&value, 1));
  }
  void put_bool(std::string_view name, bool value) { put_value<std::uint8_t>(name, value ? 1 : 0); }
  const std::string& bytes() const { return buf_; }
  std::string take() { return std::move(buf_); }

private:
  void record(std::string_view name, StateType type, const void* data, std::size_t count,
              std::size_t elem);
  std::string buf_;
};

class StateReader {
public:
  /// `origin` names the file (or buffer) in error messages.
  StateReader(std::string_view bytes, std::string origin);

  /// Expects the next record to be section `name`.
  void section(std::string_view name);
  /// Reads an array of exactly out.size() elements.
  template <class T>
  void get(std::string_view name, std::span<T> out) {
    const Header h = next(name, state_type_of<T>(), sizeof(T));
    if (h.count != out.size()) fail_count(name, h.count, out.size());
    copy_out(out.data(), h.count * sizeof(T));
  }
  template <class T>
  void get(std::string_view name, std::vector<T>& out) {
    get(name, std::span<T>(out));
  }
  /// Reads an array of any length up to max_count, resizing `out`.
  template <class T>
  void get_resize(std::string_view name, std::vector<T>& out, std::size_t max_count) {
    const Header h = next(name, state_type_of<T>(), sizeof(T));
    if (h.count > max_count) fail_count_max(name, h.count, max_count);
    out.resize(h.count);
    copy_out(out.data(), h.count * sizeof(T));
  }
  template <class T>
  T get_value(std::string_view name) {
    T v{};
    get(name, std::span<T>(&v, 1));
    return v;
  }
  bool get_bool(std::string_view name) { return get_value<std::uint8_t>(name) != 0; }

  bool at_end() const { return pos_ == bytes_.size(); }
  /// Throws unless every byte has been consumed.
  void expect_end() const;
  struct Info {
    StateType type;
    std::string name;
    std::uint64_t count;
    std::string_view data; ///< the record's payload bytes
  };
  /// Reads the next record whatever it is (for tools that list an archive).
  Info next_any();
  [[noreturn]] void fail(const std::string& message) const;

private:
  struct Header {
    std::uint64_t count;
  };
  Header next(std::string_view name, StateType type, std::size_t elem);
  void copy_out(void* dst, std::size_t bytes);
  [[noreturn]] void fail_count(std::string_view name, std::uint64_t got, std::size_t want) const;
  [[noreturn]] void fail_count_max(std::string_view name, std::uint64_t got, std::size_t max) const;
  std::string_view bytes_;
  std::string origin_;
  std::string section_;
  std::string_view pending_; ///< payload of the record `next` just read
  std::size_t pos_ = 0;
};

} // namespace capsim
