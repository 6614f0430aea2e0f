#include "khep/app/key_input.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/file.h>
#include <termios.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

namespace khep::app {
namespace {

// Shared with the signal handlers: only sig_atomic_t flags and the saved
// modes (written before the handlers are installed, read-only after).
volatile sig_atomic_t g_active = 0;  // an instance owns the terminal
volatile sig_atomic_t g_cbreak = 0;  // the terminal is in cbreak mode now
int g_fd = -1;
struct termios g_saved;
struct termios g_cbreak_modes;
bool g_atexit_registered = false;
int g_lock_fd = -1;  // the terminal opened anew, flock()ed while we own it

const int kFatalSignals[] = {SIGHUP, SIGQUIT, SIGABRT, SIGSEGV, SIGBUS, SIGFPE, SIGILL};
struct sigaction g_old_fatal[sizeof(kFatalSignals) / sizeof(kFatalSignals[0])];
struct sigaction g_old_tstp;
struct sigaction g_old_cont;

bool Foreground() { return tcgetpgrp(g_fd) == getpgrp(); }

// tcsetattr, tcgetpgrp and getpgrp are async-signal-safe (POSIX).
void RestoreModes() {
  if (g_cbreak) {
    tcsetattr(g_fd, TCSANOW, &g_saved);
    g_cbreak = 0;
  }
}

void EnterCbreak() {
  if (g_active && !g_cbreak && Foreground() && tcsetattr(g_fd, TCSANOW, &g_cbreak_modes) == 0) {
    g_cbreak = 1;
  }
}

void OnFatal(int sig) {
  const int saved_errno = errno;
  RestoreModes();
  // SA_RESETHAND put the default action back: it runs when the handler
  // returns (a fault re-executes the instruction; others are re-raised).
  raise(sig);
  errno = saved_errno;
}

void OnTstp(int sig) {
  (void)sig;
  const int saved_errno = errno;
  RestoreModes();
  // Stop as the default action would, with the terminal as it was.
  struct sigaction dfl;
  std::memset(&dfl, 0, sizeof(dfl));
  dfl.sa_handler = SIG_DFL;
  sigemptyset(&dfl.sa_mask);
  struct sigaction mine;
  sigaction(SIGTSTP, &dfl, &mine);
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGTSTP);
  raise(SIGTSTP);
  sigprocmask(SIG_UNBLOCK, &set, nullptr);  // stops here until SIGCONT
  sigaction(SIGTSTP, &mine, nullptr);
  // SIGCONT already put cbreak back; but in an orphaned process group (no
  // job control: khepd started by a program, not a shell) the kernel
  // discards the stop, there is no SIGCONT, and this does it.
  EnterCbreak();
  errno = saved_errno;
}

void OnCont(int sig) {
  (void)sig;
  const int saved_errno = errno;
  EnterCbreak();  // only in the foreground (fg); bg leaves the modes alone
  errno = saved_errno;
}

void AtExit() { RestoreModes(); }

}  // namespace

bool TerminalKeys::Start(int fd) {
  if (started_ || g_active || !isatty(fd)) return false;
  // One khepd per terminal: two would save each other's cbreak modes as
  // the terminal's and one would leave it without echo (khepd runs started
  // side by side from one shell, e.g. by a test runner). The lock is on a
  // new open file description, so processes that share the inherited
  // stdin still exclude each other; the kernel drops it when we die.
  const char* name = ttyname(fd);
  if (!name) return false;
  g_lock_fd = open(name, O_RDONLY | O_NOCTTY | O_CLOEXEC);
  if (g_lock_fd < 0 || flock(g_lock_fd, LOCK_EX | LOCK_NB) != 0 || tcgetattr(fd, &g_saved) != 0) {
    if (g_lock_fd >= 0) close(g_lock_fd);
    g_lock_fd = -1;
    return false;
  }
  g_fd = fd;
  g_cbreak_modes = g_saved;
  g_cbreak_modes.c_lflag &= ~static_cast<tcflag_t>(ICANON | ECHO);
  g_cbreak_modes.c_cc[VMIN] = 0;  // read() never waits (poll() says when)
  g_cbreak_modes.c_cc[VTIME] = 0;
  if (!g_atexit_registered) {
    std::atexit(AtExit);
    g_atexit_registered = true;
  }
  struct sigaction sa;
  std::memset(&sa, 0, sizeof(sa));
  sigemptyset(&sa.sa_mask);
  sa.sa_handler = OnFatal;
  sa.sa_flags = SA_RESETHAND;
  for (size_t i = 0; i < sizeof(kFatalSignals) / sizeof(kFatalSignals[0]); i++) {
    sigaction(kFatalSignals[i], &sa, &g_old_fatal[i]);
  }
  sa.sa_flags = SA_RESTART;
  sa.sa_handler = OnTstp;
  sigaction(SIGTSTP, &sa, &g_old_tstp);
  sa.sa_handler = OnCont;
  sigaction(SIGCONT, &sa, &g_old_cont);
  g_active = 1;
  started_ = true;
  EnterCbreak();
  return true;
}

void TerminalKeys::Stop() {
  if (!started_) return;
  // Modes first: a signal from here on finds the terminal as it was.
  g_active = 0;
  RestoreModes();
  for (size_t i = 0; i < sizeof(kFatalSignals) / sizeof(kFatalSignals[0]); i++) {
    sigaction(kFatalSignals[i], &g_old_fatal[i], nullptr);
  }
  sigaction(SIGTSTP, &g_old_tstp, nullptr);
  sigaction(SIGCONT, &g_old_cont, nullptr);
  close(g_lock_fd);
  g_lock_fd = -1;
  started_ = false;
}

std::string TerminalKeys::Read() {
  std::string keys;
  if (!started_ || !g_cbreak) return keys;
  struct pollfd p;
  p.fd = g_fd;
  p.events = POLLIN;
  p.revents = 0;
  if (poll(&p, 1, 0) != 1 || !(p.revents & POLLIN) || !Foreground()) return keys;
  char buf[64];
  const ssize_t n = read(g_fd, buf, sizeof(buf));
  if (n > 0) keys.assign(buf, static_cast<size_t>(n));
  return keys;
}

}  // namespace khep::app
