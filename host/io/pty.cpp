#include "khep/io/pty.hpp"

#include <fcntl.h>
#include <poll.h>
#include <stdlib.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <utility>

namespace khep::io {

PtyMaster::~PtyMaster() { Close(); }

PtyMaster::PtyMaster(PtyMaster&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)), slave_path_(std::move(other.slave_path_)) {}

PtyMaster& PtyMaster::operator=(PtyMaster&& other) noexcept {
  if (this != &other) {
    Close();
    fd_ = std::exchange(other.fd_, -1);
    slave_path_ = std::move(other.slave_path_);
  }
  return *this;
}

IoError PtyMaster::Open(int baud) {
  Close();
  IoError e;
  int fd = posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    e.kind = IoErrorKind::kOther;
    e.errno_value = errno;
    e.message = std::string("posix_openpt: ") + std::strerror(errno);
    return e;
  }
  char name[128];
  if (grantpt(fd) != 0 || unlockpt(fd) != 0 || ptsname_r(fd, name, sizeof(name)) != 0) {
    e.kind = IoErrorKind::kOther;
    e.errno_value = errno;
    e.message = std::string("pty setup: ") + std::strerror(errno);
    ::close(fd);
    return e;
  }
  // The line discipline's settings are shared by both ends; set them here
  // so bytes pass unchanged even before the slave is opened.
  e = ConfigureRaw8N2(fd, baud);
  if (!e.ok()) {
    ::close(fd);
    return e;
  }
  fd_ = fd;
  slave_path_ = name;
  return {};
}

void PtyMaster::Close() {
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
  slave_path_.clear();
}

size_t PtyMaster::Read(uint8_t* buf, size_t cap) {
  if (fd_ < 0) {
    return 0;
  }
  for (;;) {
    ssize_t n = ::read(fd_, buf, cap);
    if (n > 0) {
      return static_cast<size_t>(n);
    }
    if (n < 0 && errno == EINTR) {
      continue;
    }
    return 0;
  }
}

bool PtyMaster::Write(const uint8_t* buf, size_t len, int timeout_ms) {
  if (fd_ < 0) {
    return false;
  }
  uint64_t deadline = MonotonicUs() + static_cast<uint64_t>(timeout_ms) * 1000u;
  size_t done = 0;
  while (done < len) {
    ssize_t n = ::write(fd_, buf + done, len - done);
    if (n > 0) {
      done += static_cast<size_t>(n);
      continue;
    }
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
      return false;
    }
    if (MonotonicUs() >= deadline) {
      return false;
    }
    struct pollfd p = {fd_, POLLOUT, 0};
    poll(&p, 1, 10);
  }
  return true;
}

bool PtyMaster::WaitReadable(int timeout_ms) const {
  if (fd_ < 0) {
    return false;
  }
  struct pollfd p = {fd_, POLLIN, 0};
  return poll(&p, 1, timeout_ms) > 0 && (p.revents & POLLIN);
}

}  // namespace khep::io
