#include <capsim/io/signals.hpp>

#include <csignal>

namespace capsim::io {

namespace {
volatile std::sig_atomic_t g_signal = 0;

extern "C" void capsim_stop_handler(int sig) {
  if (g_signal != 0) {
    // Second signal: give up gracefully, die as the default action says.
    std::signal(sig, SIG_DFL);
    std::raise(sig);
    return;
  }
  g_signal = sig;
}
} // namespace

void install_stop_signal_handlers() {
  struct sigaction sa {};
  sa.sa_handler = capsim_stop_handler;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

int stop_signal() {
  return g_signal;
}
void clear_stop_signal() {
  g_signal = 0;
}
void request_stop(int signal_number) {
  g_signal = signal_number;
}

} // namespace capsim::io
