// capsim/interfaces/common.hpp -- small types every interface shares.
#pragma once

#include <capsim/core/params.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace capsim {

/// What a phase knows about the step it runs in. Lattice units: dt = 1 fluid step.
struct StepInfo {
  std::int64_t step = 0; ///< index of the step being taken (0-based)
  double dt = 1.0;       ///< fluid time step in lattice units (always 1 for LBM)
  int threads = 1;       ///< OpenMP threads the run uses
};

/// Scalar observables a module reports at each output interval. Column names get the module
/// instance name as prefix ("capsule.com_x"); units go into the CSV header.
class Observables {
public:
  void add(const std::string& name, const std::string& unit, double value) {
    names_.push_back(prefix_ + name);
    units_.push_back(unit);
    values_.push_back(value);
  }
  void set_prefix(std::string prefix) { prefix_ = std::move(prefix); }
  void clear() {
    names_.clear();
    units_.clear();
    values_.clear();
  }
  const std::vector<std::string>& names() const { return names_; }
  const std::vector<std::string>& units() const { return units_; }
  const std::vector<double>& values() const { return values_; }

private:
  std::string prefix_;
  std::vector<std::string> names_, units_;
  std::vector<double> values_;
};

} // namespace capsim
