// Keys typed on khepd's terminal while it runs (the space bar is "food
// here", as in the 2016 system). Only when the file descriptor is a tty:
// the terminal goes to cbreak mode (no line buffering, no echo; ISIG stays
// on, so ^C and ^\ still signal) and is read without blocking. Its modes
// are restored on every way out: the destructor, exit(), a fatal signal
// (SIGHUP, SIGQUIT, SIGABRT, SIGSEGV, SIGBUS, SIGFPE, SIGILL: restored,
// then the signal's default action), and around a stop (^Z: restored
// while stopped, cbreak again on SIGCONT in the foreground). A process in
// the background never changes the modes or reads (that would stop it with
// SIGTTOU / SIGTTIN). SIGINT and SIGTERM stay the daemon's: its loop ends
// and the destructor restores. Not a tty: Start() returns false and Read()
// is always empty. One instance at a time (the handlers share its state),
// and one process per terminal (an flock on the tty device: a second khepd
// on the same terminal reads no keys and leaves the modes alone).
#ifndef KHEP_HOST_APP_KEY_INPUT_HPP_
#define KHEP_HOST_APP_KEY_INPUT_HPP_

#include <unistd.h>

#include <string>

namespace khep::app {

class TerminalKeys {
 public:
  TerminalKeys() = default;
  ~TerminalKeys() { Stop(); }
  TerminalKeys(const TerminalKeys&) = delete;
  TerminalKeys& operator=(const TerminalKeys&) = delete;

  // True when fd is a terminal and keys will be read (false: not a tty,
  // another instance is active, or another process holds the terminal).
  bool Start(int fd = STDIN_FILENO);
  // Restores the terminal and the signal handlers (idempotent).
  void Stop();
  // The bytes typed since the last call; empty when inactive or in the
  // background. Never blocks.
  std::string Read();
  bool active() const { return started_; }

 private:
  bool started_ = false;
};

}  // namespace khep::app

#endif  // KHEP_HOST_APP_KEY_INPUT_HPP_
