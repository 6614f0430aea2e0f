// Serial port over termios: the only code in khepd that touches a tty.
//
// The Khepera II talks RS-232 at 9600..115200 baud, 8 data bits, no parity,
// 2 stop bits, no flow control (khepera2-hardware.md section 4). A port is
// opened raw and non-blocking, exclusively (TIOCEXCL for other openers plus
// an flock(2) advisory lock, which also holds against root, which TIOCEXCL
// does not stop), and its stale input is flushed.
//
// Errors are values, not exceptions: the daemon reopens a vanished port in a
// loop, so "no such port" is an expected result there. Each error carries a
// message meant for the user, with the usual fix where there is one.
#ifndef KHEP_HOST_IO_SERIAL_PORT_HPP_
#define KHEP_HOST_IO_SERIAL_PORT_HPP_

#include <cstddef>
#include <cstdint>
#include <string>

namespace khep::io {

enum class IoErrorKind {
  kOk = 0,
  kNoSuchPort,        // ENOENT, ENXIO, ENODEV: nothing at that path (now)
  kBusy,              // another process holds the port (TIOCEXCL or flock)
  kPermissionDenied,  // EACCES, EPERM: usually not in the dialout group
  kNotATty,           // the path exists but is not a terminal
  kBadBaud,           // baud rate not one of kSupportedBauds
  kClosed,            // the port was closed or hung up (peer gone, cable out)
  kOther,             // anything else; message has strerror
};

struct IoError {
  IoErrorKind kind = IoErrorKind::kOk;
  int errno_value = 0;  // errno of the failing call, 0 when none
  std::string message;  // one line for the user; empty when kind is kOk

  bool ok() const { return kind == IoErrorKind::kOk; }
};

// Baud rates the Khepera II's running modes offer (hardware sheet 8.1).
inline constexpr int kSupportedBauds[] = {9600, 19200, 38400, 57600, 115200};
bool IsSupportedBaud(int baud);

// Bytes per second of 8N2 framing: 11 bits a byte (start, 8 data, 2 stop).
constexpr int BytesPerSecond8N2(int baud) { return baud / 11; }

// Result of a read: bytes read (0: nothing available now), or an error.
struct ReadResult {
  size_t n = 0;
  IoError error;
};

// One open serial port. Move-only; closing releases the lock. Not
// thread-safe: one owner (the link) reads and writes it.
class SerialPort {
 public:
  SerialPort() = default;
  ~SerialPort();
  SerialPort(SerialPort&& other) noexcept;
  SerialPort& operator=(SerialPort&& other) noexcept;
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;

  // Opens path raw 8N2 at baud, exclusively and non-blocking, and flushes
  // pending input and output. On failure the port stays closed and the
  // returned error says why (see IoErrorKind); never throws.
  IoError Open(const std::string& path, int baud);
  void Close();
  bool is_open() const { return fd_ >= 0; }
  int fd() const { return fd_; }
  const std::string& path() const { return path_; }
  int baud() const { return baud_; }

  // Reads up to cap bytes that are available now; never blocks. A hangup
  // (pty master closed, USB adapter unplugged) gives kClosed.
  ReadResult Read(uint8_t* buf, size_t cap);

  // Writes all len bytes, waiting for the port to drain for at most
  // timeout_ms in total. Returns kOk, kClosed on hangup, or kOther with
  // "write timeout" when the port did not take the bytes in time.
  IoError Write(const uint8_t* buf, size_t len, int timeout_ms);

  // Waits until the port is readable or timeout_ms passed. Returns true
  // when readable or hung up (the next Read says which).
  bool WaitReadable(int timeout_ms) const;

 private:
  int fd_ = -1;
  int baud_ = 0;
  std::string path_;
};

// Configures fd as a raw 8N2 terminal at baud (no echo, no canonical mode,
// no flow control, no CR/LF translation, VMIN 1, VTIME 0; with
// O_NONBLOCK reads never wait). Used by
// SerialPort and by the pty helpers. Returns kOk or the failing call.
IoError ConfigureRaw8N2(int fd, int baud);

// Monotonic host clock in microseconds (CLOCK_MONOTONIC). For link timers
// and log stamps only; pipeline decisions use robot time.
uint64_t MonotonicUs();

}  // namespace khep::io

#endif  // KHEP_HOST_IO_SERIAL_PORT_HPP_
