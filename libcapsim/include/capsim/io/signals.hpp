// capsim/io/signals.hpp -- opt-in graceful stop on SIGINT / SIGTERM.
//
// A driver that calls install_stop_signal_handlers() gets a flag instead of a dead process:
// the first SIGINT or SIGTERM sets it, OutputWriter::stop_requested() sees it after the current
// step, the run writes a checkpoint and returns (the capsim driver then exits with code 5). A
// second signal while the first is being handled restores the default action and re-raises
// it, so an impatient Ctrl-C still kills the process. The library never installs the handlers
// by itself: a program that links libcapsim keeps control of its signals.
#pragma once

namespace capsim::io {

void install_stop_signal_handlers();
/// The signal number that asked the run to stop, or 0.
int stop_signal();
/// Forgets a received signal (tests; a driver that runs several scenes).
void clear_stop_signal();
/// Sets the flag as a signal would (tests; embedding codes with their own signal handling).
void request_stop(int signal_number);

} // namespace capsim::io
