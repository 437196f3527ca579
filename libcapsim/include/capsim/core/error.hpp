// capsim/core/error.hpp -- the exception hierarchy and always-on checks.
//
// Every error capsim raises derives from capsim::Error, so a driver needs one catch.
//  - ConfigError: bad input. Carries the full key path ("bodies[1].radius"), the offending
//    value, the allowed range and the unit, so the message alone tells the user what to fix.
//  - NumericalInstability: a run went (or would go) bad. Carries step, phase, module, location
//    and the value that tripped the check.
// The library never calls exit() and never prints: callers decide what to do.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace capsim {

class Error : public std::runtime_error {
public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

/// Bad input: a scene key, a --set override or a parameter struct built in C++.
class ConfigError : public Error {
public:
  ConfigError(std::string key_path, std::string value, std::string allowed, std::string unit,
              std::string message = {});
  const std::string& key_path() const noexcept { return key_path_; }
  const std::string& value() const noexcept { return value_; }
  const std::string& allowed() const noexcept { return allowed_; }
  const std::string& unit() const noexcept { return unit_; }

private:
  std::string key_path_, value_, allowed_, unit_;
};

/// A numerical failure (NaN/Inf, a violated stability bound), detected during or before a run.
class NumericalInstability : public Error {
public:
  NumericalInstability(std::int64_t step, std::string phase, std::string module,
                       std::string location, double value, std::string message);
  std::int64_t step() const noexcept { return step_; }
  const std::string& phase() const noexcept { return phase_; }
  const std::string& module() const noexcept { return module_; }
  const std::string& location() const noexcept { return location_; }
  double value() const noexcept { return value_; }

private:
  std::int64_t step_;
  std::string phase_, module_, location_;
  double value_;
};

/// An I/O failure (cannot create the output folder, write a file, read a checkpoint).
class IoError : public Error {
public:
  using Error::Error;
};

namespace detail {
[[noreturn]] void check_failed(const char* expr, const char* file, int line,
                               const std::string& msg);
}

} // namespace capsim

/// Always-on cheap check of an internal invariant; throws capsim::Error with file and line.
#define CAPSIM_CHECK(cond, msg)                                                                    \
  do {                                                                                             \
    if (!(cond)) ::capsim::detail::check_failed(#cond, __FILE__, __LINE__, (msg));                 \
  } while (0)

/// Debug-only assertion (compiled out with NDEBUG); for checks on hot paths.
#ifdef NDEBUG
#define CAPSIM_ASSERT(cond) ((void)0)
#else
#define CAPSIM_ASSERT(cond) CAPSIM_CHECK(cond, "assertion failed")
#endif
