// host/io over real pseudo-terminals: raw 8N2 settings, exclusive open,
// the error kinds and their messages, hangup detection.
#include <fcntl.h>
#include <pwd.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <termios.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <string>

#include "khep/io/pty.hpp"
#include "khep/io/serial_port.hpp"

#include "cmocka_cpp.hpp"

namespace {

using khep::io::IoErrorKind;
using khep::io::PtyMaster;
using khep::io::SerialPort;

bool Contains(const std::string& s, const char* what) { return s.find(what) != std::string::npos; }

void test_raw_8n2_at_every_baud(void** state) {
  (void)state;
  for (int baud : khep::io::kSupportedBauds) {
    PtyMaster pty;
    assert_true(pty.Open(baud).ok());
    SerialPort port;
    khep::io::IoError e = port.Open(pty.slave_path(), baud);
    if (!e.ok()) fail_msg("open at %d: %s", baud, e.message.c_str());
    struct termios t;
    assert_int_equal(tcgetattr(port.fd(), &t), 0);
    assert_true((t.c_cflag & CSIZE) == CS8);
    assert_true(t.c_cflag & CSTOPB);
    assert_false(t.c_cflag & PARENB);
    assert_false(t.c_cflag & CRTSCTS);
    assert_false(t.c_lflag & (ICANON | ECHO | ISIG));
    assert_false(t.c_iflag & (IXON | ICRNL | INLCR));
    assert_false(t.c_oflag & OPOST);
    speed_t want = baud == 9600    ? B9600
                   : baud == 19200 ? B19200
                   : baud == 38400 ? B38400
                   : baud == 57600 ? B57600
                                   : B115200;
    assert_int_equal(cfgetospeed(&t), want);
    assert_int_equal(cfgetispeed(&t), want);
    assert_true(fcntl(port.fd(), F_GETFL) & O_NONBLOCK);
  }
}

void test_bytes_pass_unchanged_both_ways(void** state) {
  (void)state;
  PtyMaster pty;
  assert_true(pty.Open().ok());
  SerialPort port;
  assert_true(port.Open(pty.slave_path(), 115200).ok());
  uint8_t all[256];
  for (int i = 0; i < 256; i++) all[i] = static_cast<uint8_t>(i);  // CR, LF, XON, ^C ...
  assert_true(pty.Write(all, sizeof(all)));
  uint8_t got[512];
  size_t n = 0;
  for (int tries = 0; n < sizeof(all) && tries < 100; tries++) {
    port.WaitReadable(10);
    khep::io::ReadResult r = port.Read(got + n, sizeof(got) - n);
    assert_true(r.error.ok());
    n += r.n;
  }
  assert_int_equal(n, sizeof(all));
  assert_memory_equal(got, all, sizeof(all));
  // Nothing waiting: a non-blocking read returns 0, not an error.
  khep::io::ReadResult none = port.Read(got, sizeof(got));
  assert_true(none.error.ok());
  assert_int_equal(none.n, 0);

  assert_true(port.Write(all, sizeof(all), 1000).ok());
  n = 0;
  for (int tries = 0; n < sizeof(all) && tries < 100; tries++) {
    pty.WaitReadable(10);
    n += pty.Read(got + n, sizeof(got) - n);
  }
  assert_int_equal(n, sizeof(all));
  assert_memory_equal(got, all, sizeof(all));
}

void test_no_such_port(void** state) {
  (void)state;
  SerialPort port;
  khep::io::IoError e = port.Open("/dev/khep-no-such-port", 115200);
  assert_int_equal(e.kind, IoErrorKind::kNoSuchPort);
  assert_true(Contains(e.message, "no such port /dev/khep-no-such-port"));
  assert_false(port.is_open());
}

void test_not_a_tty(void** state) {
  (void)state;
  SerialPort port;
  khep::io::IoError e = port.Open("/dev/null", 115200);
  assert_int_equal(e.kind, IoErrorKind::kNotATty);
  assert_true(Contains(e.message, "not a tty"));
  char path[] = "/tmp/khep-io-test-XXXXXX";
  int fd = mkstemp(path);
  assert_true(fd >= 0);
  close(fd);
  e = port.Open(path, 115200);
  assert_int_equal(e.kind, IoErrorKind::kNotATty);
  unlink(path);
}

void test_bad_baud(void** state) {
  (void)state;
  PtyMaster pty;
  assert_true(pty.Open().ok());
  SerialPort port;
  khep::io::IoError e = port.Open(pty.slave_path(), 14400);
  assert_int_equal(e.kind, IoErrorKind::kBadBaud);
  assert_true(Contains(e.message, "14400"));
  assert_false(khep::io::IsSupportedBaud(230400));
}

void test_port_busy(void** state) {
  (void)state;
  PtyMaster pty;
  assert_true(pty.Open().ok());
  SerialPort first;
  assert_true(first.Open(pty.slave_path(), 115200).ok());
  // A second opener in this process (flock is per open file) ...
  SerialPort second;
  khep::io::IoError e = second.Open(pty.slave_path(), 115200);
  assert_int_equal(e.kind, IoErrorKind::kBusy);
  assert_true(Contains(e.message, "busy"));
  // ... and in another process.
  pid_t pid = fork();
  if (pid == 0) {
    SerialPort other;
    _exit(other.Open(pty.slave_path(), 115200).kind == IoErrorKind::kBusy ? 0 : 1);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  assert_true(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  // Released on close.
  first.Close();
  assert_true(second.Open(pty.slave_path(), 115200).ok());
}

void test_permission_denied_names_dialout(void** state) {
  (void)state;
  PtyMaster pty;
  assert_true(pty.Open().ok());
  assert_int_equal(chmod(pty.slave_path().c_str(), 0), 0);
  pid_t pid = fork();
  if (pid == 0) {
    if (geteuid() == 0) {
      // root ignores file modes: try as nobody.
      struct passwd* pw = getpwnam("nobody");
      if (!pw || setgid(pw->pw_gid) != 0 || setuid(pw->pw_uid) != 0) _exit(3);
    }
    SerialPort port;
    khep::io::IoError e = port.Open(pty.slave_path(), 115200);
    _exit(e.kind == IoErrorKind::kPermissionDenied && Contains(e.message, "dialout") ? 0 : 1);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  assert_true(WIFEXITED(status));
  assert_int_equal(WEXITSTATUS(status), 0);
}

void test_hangup_is_closed(void** state) {
  (void)state;
  PtyMaster pty;
  assert_true(pty.Open().ok());
  SerialPort port;
  assert_true(port.Open(pty.slave_path(), 115200).ok());
  pty.Close();  // the USB adapter is pulled out
  assert_true(port.WaitReadable(100));
  uint8_t buf[8];
  khep::io::ReadResult r = port.Read(buf, sizeof(buf));
  assert_int_equal(r.error.kind, IoErrorKind::kClosed);
  assert_true(Contains(r.error.message, "closed"));
  // And the path is gone, so a reopen reports "no such port".
  SerialPort again;
  assert_int_equal(again.Open(port.path(), 115200).kind, IoErrorKind::kNoSuchPort);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_raw_8n2_at_every_baud),
      cmocka_unit_test(test_bytes_pass_unchanged_both_ways),
      cmocka_unit_test(test_no_such_port),
      cmocka_unit_test(test_not_a_tty),
      cmocka_unit_test(test_bad_baud),
      cmocka_unit_test(test_port_busy),
      cmocka_unit_test(test_permission_denied_names_dialout),
      cmocka_unit_test(test_hangup_is_closed),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
