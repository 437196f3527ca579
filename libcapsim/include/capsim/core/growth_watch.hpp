// capsim/core/growth_watch.hpp -- detects an oscillation whose amplitude grows exponentially.
//
// A run-time check for linear instabilities that start from round-off and grow for thousands
// of steps before they show in any physical observable. It is fed one sample s_n of a slowly
// varying signal per step and looks at its second difference a_n = s_n - 2 s_{n-1} + s_{n-2},
// which removes drifts and keeps oscillations (a mode of period T keeps a fraction
// (2 sin(pi/T))^4 of its energy: 6e-4 at T = 40, against 1.6e-7 for a drift of period 1,000).
// Per window of W samples it takes the energy e_j = mean of a_n^2. It fires when
//   - the energy rose in each of the last `min_windows` or more windows (a run), by at least a
//     factor `rise` over the whole run, and
//   - it rose steadily over the last `min_windows` windows: the largest of their factors
//     ln(e_j / e_{j-1}) is at most `steadiness` times the smallest.
//
// Why this shape: a linear mode growing at energy rate r gains the same factor e^(rW) in every
// window (measured on the capsule's breathing mode: within +-3 %), so its run never breaks, it
// is steady, and it fires after ln(rise)/r steps (r = 1e-3/step, rise 100: 4,600 steps).
// Everything else that makes an oscillation's energy rise does it unevenly: a ringing excited
// by a single event (a bond forming, a cell covered) jumps in one or two windows and then
// decays; a driven process (a capsule sinking into its bonds, cells flickering across a
// surface) rises by factors that scatter (measured: 1.3 to 86 from one window to the next);
// stationary noise rises and falls at random (a run of k rising windows has probability 1/k!).
// Not seen: growth slower than about 3e-4/step for W = 512 (below that the window-to-window
// ripple of a mode's energy, +-3 %, is no longer small against the factor e^(rW)).
//
// Plain data, no allocation; state() / set_state() give the whole state for checkpoints.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>

namespace capsim {

class GrowthWatch {
public:
  static constexpr int max_min_windows = 8;

  /// window: samples per window (> 0); rise: energy factor over a run that fires (> 1);
  /// min_windows: shortest run that fires, and the windows whose growth must be steady
  /// (2 ... max_min_windows); steadiness: largest ratio of their log-factors (>= 1).
  GrowthWatch(std::int64_t window, double rise, int min_windows = 4, double steadiness = 1.5)
      : window_(window), rise_(rise), steadiness_(steadiness),
        min_windows_(std::clamp(min_windows, 2, max_min_windows)) {}

  /// Adds the sample of one step; true when this sample completed a window that fires.
  bool add(double s) {
    if (have_ < 2) {
      s2_ = s1_;
      s1_ = s;
      ++have_;
      return false;
    }
    const double a = s - 2.0 * s1_ + s2_;
    s2_ = s1_;
    s1_ = s;
    acc_ += a * a;
    if (++count_ < window_) return false;
    const double e = acc_ / double(count_);
    acc_ = 0;
    count_ = 0;
    if (e_last_ > 0 && e > e_last_) {
      const double lg = std::log(e / e_last_);
      lg_[std::size_t(run_ % max_min_windows)] = lg;
      ++run_;
      run_log_rise_ += lg;
    } else {
      run_ = 0;
      run_log_rise_ = 0;
    }
    e_last_ = e;
    return fired();
  }

  /// The last completed window's energy (mean a^2; -1 before the first window).
  double energy() const { return e_last_; }
  /// Windows in the current run of rising energy, and the energy factor over it.
  int run_windows() const { return run_; }
  double run_rise() const { return std::exp(run_log_rise_); }
  /// Mean energy growth rate over the current run [1/sample] (0 without a run).
  double growth_rate() const {
    return run_ > 0 ? run_log_rise_ / (double(run_) * double(window_)) : 0.0;
  }
  bool fired() const {
    if (run_ < min_windows_ || run_log_rise_ < std::log(rise_)) return false;
    double lo = lg_[std::size_t((run_ - 1) % max_min_windows)], hi = lo;
    for (int k = 2; k <= min_windows_; ++k) {
      const double lg = lg_[std::size_t((run_ - k) % max_min_windows)];
      lo = std::min(lo, lg);
      hi = std::max(hi, lg);
    }
    return hi <= steadiness_ * lo;
  }
  std::int64_t window() const { return window_; }

  /// The whole state (for checkpoints): s1, s2, samples seen (<= 2), accumulator, samples in
  /// the window, last energy, run length, log of the run's rise, the last log-factors.
  static constexpr std::size_t state_size = 8 + max_min_windows;
  std::array<double, state_size> state() const {
    std::array<double, state_size> st{s1_,     s2_,          double(have_), acc_, double(count_),
                                      e_last_, double(run_), run_log_rise_};
    std::copy(lg_.begin(), lg_.end(), st.begin() + 8);
    return st;
  }
  void set_state(const std::array<double, state_size>& st) {
    s1_ = st[0];
    s2_ = st[1];
    have_ = int(st[2]);
    acc_ = st[3];
    count_ = std::int64_t(st[4]);
    e_last_ = st[5];
    run_ = int(st[6]);
    run_log_rise_ = st[7];
    std::copy(st.begin() + 8, st.end(), lg_.begin());
  }

private:
  std::int64_t window_;
  double rise_, steadiness_;
  int min_windows_;
  double s1_ = 0, s2_ = 0;                   // the two samples before
  int have_ = 0;                             // samples seen, up to 2
  double acc_ = 0;                           // sum of a^2 in the current window
  std::int64_t count_ = 0;                   // samples in the current window
  double e_last_ = -1;                       // energy of the last completed window
  int run_ = 0;                              // consecutive windows with rising energy
  double run_log_rise_ = 0;                  // log of their energy factor
  std::array<double, max_min_windows> lg_{}; // log-factors of the run's last windows (ring)
};

} // namespace capsim
