// capsim/core/log.hpp -- the library logs through a sink the caller installs; it never prints.
#pragma once

#include <functional>
#include <string>
#include <string_view>
#include <utility>

namespace capsim {

enum class LogLevel { Debug, Info, Warning };

/// A log sink is a callable. The default sink drops everything.
class Log {
public:
  using Sink = std::function<void(LogLevel, std::string_view)>;
  Log() = default;
  explicit Log(Sink sink) : sink_(std::move(sink)) {}
  void debug(std::string_view msg) const { emit(LogLevel::Debug, msg); }
  void info(std::string_view msg) const { emit(LogLevel::Info, msg); }
  void warn(std::string_view msg) const { emit(LogLevel::Warning, msg); }
  void emit(LogLevel level, std::string_view msg) const {
    if (sink_) sink_(level, msg);
  }

private:
  Sink sink_;
};

} // namespace capsim
