#include "khep/io/serial_port.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/file.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <utility>

namespace khep::io {
namespace {

speed_t BaudConstant(int baud) {
  switch (baud) {
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    default:
      return B0;
  }
}

IoError Fail(IoErrorKind kind, int err, std::string message) {
  IoError e;
  e.kind = kind;
  e.errno_value = err;
  e.message = std::move(message);
  return e;
}

IoError FromOpenErrno(const std::string& path, int err) {
  switch (err) {
    case ENOENT:
    case ENXIO:
    case ENODEV:
      return Fail(IoErrorKind::kNoSuchPort, err,
                  "no such port " + path + " (" + std::strerror(err) +
                      "): is the robot's cable or USB adapter plugged in? "
                      "ls /dev/ttyUSB* /dev/ttyS* /dev/serial/by-id");
    case EACCES:
    case EPERM:
      return Fail(IoErrorKind::kPermissionDenied, err,
                  "permission denied opening " + path +
                      ": add yourself to the dialout group "
                      "(sudo usermod -aG dialout $USER), then log out and in");
    case EBUSY:
      return Fail(
          IoErrorKind::kBusy, err,
          "port busy: " + path + " is opened exclusively by another process (fuser " + path + ")");
    case ENOTTY:
      return Fail(IoErrorKind::kNotATty, err, path + " is not a tty");
    default:
      return Fail(IoErrorKind::kOther, err, "cannot open " + path + ": " + std::strerror(err));
  }
}

}  // namespace

bool IsSupportedBaud(int baud) { return BaudConstant(baud) != B0; }

uint64_t MonotonicUs() {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<uint64_t>(ts.tv_sec) * 1000000u + static_cast<uint64_t>(ts.tv_nsec) / 1000u;
}

IoError ConfigureRaw8N2(int fd, int baud) {
  speed_t speed = BaudConstant(baud);
  if (speed == B0) {
    return Fail(IoErrorKind::kBadBaud, 0,
                "unsupported baud rate " + std::to_string(baud) +
                    " (the Khepera II offers 9600, 19200, 38400, 57600, "
                    "115200)");
  }
  struct termios t;
  if (tcgetattr(fd, &t) != 0) {
    int err = errno;
    if (err == ENOTTY || err == EINVAL) {
      return Fail(IoErrorKind::kNotATty, err, "not a tty");
    }
    return Fail(IoErrorKind::kOther, err, std::string("tcgetattr: ") + std::strerror(err));
  }
  cfmakeraw(&t);
  t.c_cflag &= ~static_cast<tcflag_t>(CSIZE | PARENB | CRTSCTS);
  t.c_cflag |= CS8 | CSTOPB | CREAD | CLOCAL;
  t.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
  // VMIN 1 with O_NONBLOCK: no data reads as EAGAIN, so a read of 0 bytes
  // means hangup (with VMIN 0 Linux returns 0 for "no data" as well).
  t.c_cc[VMIN] = 1;
  t.c_cc[VTIME] = 0;
  cfsetispeed(&t, speed);
  cfsetospeed(&t, speed);
  if (tcsetattr(fd, TCSANOW, &t) != 0) {
    int err = errno;
    return Fail(IoErrorKind::kOther, err, std::string("tcsetattr: ") + std::strerror(err));
  }
  return {};
}

SerialPort::~SerialPort() { Close(); }

SerialPort::SerialPort(SerialPort&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)), baud_(other.baud_), path_(std::move(other.path_)) {}

SerialPort& SerialPort::operator=(SerialPort&& other) noexcept {
  if (this != &other) {
    Close();
    fd_ = std::exchange(other.fd_, -1);
    baud_ = other.baud_;
    path_ = std::move(other.path_);
  }
  return *this;
}

IoError SerialPort::Open(const std::string& path, int baud) {
  Close();
  if (!IsSupportedBaud(baud)) {
    return ConfigureRaw8N2(-1, baud);  // the kBadBaud message
  }
  int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    return FromOpenErrno(path, errno);
  }
  if (!isatty(fd)) {
    ::close(fd);
    return Fail(IoErrorKind::kNotATty, ENOTTY,
                path +
                    " is not a tty (a serial port looks like "
                    "/dev/ttyUSB0 or /dev/ttyS0)");
  }
  if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
    int err = errno;
    ::close(fd);
    if (err == EWOULDBLOCK) {
      return Fail(IoErrorKind::kBusy, err,
                  "port busy: another process holds " + path + " (fuser " + path + ")");
    }
    return Fail(IoErrorKind::kOther, err, "flock " + path + ": " + std::strerror(err));
  }
  // Other openers now get EBUSY (root is exempt; the flock covers it).
  if (ioctl(fd, TIOCEXCL) != 0) {
    int err = errno;
    ::close(fd);
    return Fail(IoErrorKind::kOther, err, "TIOCEXCL " + path + ": " + std::strerror(err));
  }
  IoError e = ConfigureRaw8N2(fd, baud);
  if (!e.ok()) {
    ::close(fd);
    e.message = path + ": " + e.message;
    return e;
  }
  tcflush(fd, TCIOFLUSH);
  fd_ = fd;
  baud_ = baud;
  path_ = path;
  return {};
}

void SerialPort::Close() {
  if (fd_ >= 0) {
    ioctl(fd_, TIOCNXCL);
    ::close(fd_);  // also releases the flock
    fd_ = -1;
  }
}

ReadResult SerialPort::Read(uint8_t* buf, size_t cap) {
  ReadResult r;
  if (fd_ < 0) {
    r.error = Fail(IoErrorKind::kClosed, 0, "port not open");
    return r;
  }
  for (;;) {
    ssize_t n = ::read(fd_, buf, cap);
    if (n > 0) {
      r.n = static_cast<size_t>(n);
      return r;
    }
    if (n < 0 && errno == EINTR) {
      continue;
    }
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      return r;
    }
    // n == 0 on a tty means hangup; EIO is a pty whose master closed.
    int err = n == 0 ? 0 : errno;
    r.error = Fail(IoErrorKind::kClosed, err,
                   path_ + ": port closed (" + (err ? std::strerror(err) : "hangup") + ")");
    return r;
  }
}

IoError SerialPort::Write(const uint8_t* buf, size_t len, int timeout_ms) {
  if (fd_ < 0) {
    return Fail(IoErrorKind::kClosed, 0, "port not open");
  }
  uint64_t deadline_us = MonotonicUs() + static_cast<uint64_t>(timeout_ms) * 1000u;
  size_t done = 0;
  while (done < len) {
    ssize_t n = ::write(fd_, buf + done, len - done);
    if (n > 0) {
      done += static_cast<size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) {
      continue;
    }
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK) {
      int err = errno;
      return Fail(IoErrorKind::kClosed, err, path_ + ": write failed (" + std::strerror(err) + ")");
    }
    uint64_t now = MonotonicUs();
    if (now >= deadline_us) {
      return Fail(IoErrorKind::kOther, EAGAIN, path_ + ": write timeout");
    }
    struct pollfd p = {fd_, POLLOUT, 0};
    int wait_ms = static_cast<int>((deadline_us - now + 999u) / 1000u);
    if (poll(&p, 1, wait_ms) > 0 && (p.revents & (POLLHUP | POLLERR))) {
      return Fail(IoErrorKind::kClosed, EIO, path_ + ": port closed (hangup)");
    }
  }
  return {};
}

bool SerialPort::WaitReadable(int timeout_ms) const {
  if (fd_ < 0) {
    return false;
  }
  struct pollfd p = {fd_, POLLIN, 0};
  // EINTR returns early on purpose: a signal (SIGINT) must reach the loop.
  return poll(&p, 1, timeout_ms) > 0;
}

}  // namespace khep::io
