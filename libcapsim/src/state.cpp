#include <capsim/io/state.hpp>

#include <cstring>
#include <fmt/format.h>

namespace capsim {

namespace {
constexpr std::size_t kMaxName = 256;
std::size_t element_size(StateType t) {
  switch (t) {
  case StateType::section: return 0;
  case StateType::f64:
  case StateType::i64:
  case StateType::u64: return 8;
  case StateType::i32:
  case StateType::u32: return 4;
  case StateType::i8:
  case StateType::u8: return 1;
  }
  return 0;
}
} // namespace

const char* to_string(StateType t) {
  switch (t) {
  case StateType::section: return "section";
  case StateType::f64: return "f64";
  case StateType::i64: return "i64";
  case StateType::u64: return "u64";
  case StateType::i32: return "i32";
  case StateType::u32: return "u32";
  case StateType::i8: return "i8";
  case StateType::u8: return "u8";
  }
  return "?";
}

void StateWriter::section(std::string_view name) {
  record(name, StateType::section, nullptr, 0, 0);
}

void StateWriter::record(std::string_view name, StateType type, const void* data, std::size_t count,
                         std::size_t elem) {
  CAPSIM_CHECK(!name.empty() && name.size() <= kMaxName, "state record names are 1-256 bytes");
  const auto n16 = static_cast<std::uint16_t>(name.size());
  const auto c64 = static_cast<std::uint64_t>(count);
  buf_.push_back(static_cast<char>(type));
  buf_.append(reinterpret_cast<const char*>(&n16), sizeof n16);
  buf_.append(name);
  buf_.append(reinterpret_cast<const char*>(&c64), sizeof c64);
  if (count) buf_.append(static_cast<const char*>(data), count * elem);
}

StateReader::StateReader(std::string_view bytes, std::string origin)
    : bytes_(bytes), origin_(std::move(origin)) {}

void StateReader::fail(const std::string& message) const {
  throw CheckpointError(fmt::format("checkpoint '{}'{}, byte {}: {}", origin_,
                                    section_.empty() ? "" : ", section '" + section_ + "'", pos_,
                                    message));
}

StateReader::Info StateReader::next_any() {
  Info info{};
  const std::size_t left = bytes_.size() - pos_;
  if (left < 1 + 2) fail("truncated: record header expected");
  const auto type_byte = static_cast<std::uint8_t>(bytes_[pos_]);
  if (type_byte > static_cast<std::uint8_t>(StateType::u8))
    fail(fmt::format("unknown record type {} (corrupted file?)", type_byte));
  info.type = static_cast<StateType>(type_byte);
  std::uint16_t n16 = 0;
  std::memcpy(&n16, bytes_.data() + pos_ + 1, sizeof n16);
  if (n16 == 0 || n16 > kMaxName) fail(fmt::format("bad record name length {}", n16));
  if (left < 1 + 2 + std::size_t(n16) + 8) fail("truncated inside a record header");
  info.name.assign(bytes_.data() + pos_ + 3, n16);
  std::uint64_t c64 = 0;
  std::memcpy(&c64, bytes_.data() + pos_ + 3 + n16, sizeof c64);
  const std::size_t head = 3 + std::size_t(n16) + 8;
  const std::size_t elem = element_size(info.type);
  if (info.type == StateType::section && c64 != 0) fail("section record with a payload");
  if (elem && c64 > (left - head) / elem)
    fail(fmt::format("truncated: record '{}' claims {} elements of {} bytes, {} bytes are left",
                     info.name, c64, elem, left - head));
  info.count = c64;
  info.data = bytes_.substr(pos_ + head, std::size_t(c64) * elem);
  pos_ += head + std::size_t(c64) * elem;
  if (info.type == StateType::section) section_ = info.name;
  return info;
}

StateReader::Header StateReader::next(std::string_view name, StateType type, std::size_t elem) {
  const std::size_t start = pos_;
  const std::string sec = section_;
  const Info info = next_any();
  if (info.name != name || info.type != type) {
    pos_ = start;
    section_ = sec;
    fail(fmt::format("expected record '{}' ({}), found '{}' ({}): the checkpoint was written by "
                     "a different module or module version",
                     name, to_string(type), info.name, to_string(info.type)));
  }
  (void)elem;
  // copy_out reads from the record's payload, which next_any has already skipped.
  pending_ = info.data;
  return {info.count};
}

void StateReader::copy_out(void* dst, std::size_t bytes) {
  CAPSIM_CHECK(bytes == pending_.size(), "state record size mismatch");
  if (bytes) std::memcpy(dst, pending_.data(), bytes);
  pending_ = {};
}

void StateReader::section(std::string_view name) {
  next(name, StateType::section, 0);
}

void StateReader::expect_end() const {
  if (!at_end())
    fail(fmt::format("{} bytes left over after the last record", bytes_.size() - pos_));
}

void StateReader::fail_count(std::string_view name, std::uint64_t got, std::size_t want) const {
  fail(fmt::format("record '{}' has {} elements, this scene needs {} (a checkpoint of a "
                   "different scene?)",
                   name, got, want));
}

void StateReader::fail_count_max(std::string_view name, std::uint64_t got, std::size_t max) const {
  fail(fmt::format("record '{}' has {} elements, at most {} are allowed", name, got, max));
}

} // namespace capsim
