#include "khep/sim/pty.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

namespace khep::sim {
namespace {

bool BaudConstant(int baud, speed_t* s) {
  switch (baud) {
    case 9600:
      *s = B9600;
      return true;
    case 19200:
      *s = B19200;
      return true;
    case 38400:
      *s = B38400;
      return true;
    case 57600:
      *s = B57600;
      return true;
    case 115200:
      *s = B115200;
      return true;
    case 230400:
      *s = B230400;
      return true;
    default:
      return false;
  }
}

std::string Errno(const char* what) { return std::string(what) + ": " + std::strerror(errno); }

}  // namespace

Pty::~Pty() { Close(); }

void Pty::Close() {
  if (!link_path_.empty()) ::unlink(link_path_.c_str());
  link_path_.clear();
  if (slave_ >= 0) ::close(slave_);
  if (master_ >= 0) ::close(master_);
  slave_ = master_ = -1;
}

bool Pty::Open(int baud, std::string* err) {
  speed_t speed;
  if (!BaudConstant(baud, &speed)) {
    *err = "unsupported baud rate " + std::to_string(baud);
    return false;
  }
  master_ = ::posix_openpt(O_RDWR | O_NOCTTY);
  if (master_ < 0) {
    *err = Errno("posix_openpt");
    return false;
  }
  if (::grantpt(master_) != 0 || ::unlockpt(master_) != 0) {
    *err = Errno("grantpt/unlockpt");
    return false;
  }
  const char* name = ::ptsname(master_);
  if (name == nullptr) {
    *err = Errno("ptsname");
    return false;
  }
  slave_path_ = name;
  slave_ = ::open(name, O_RDWR | O_NOCTTY | O_NONBLOCK);
  if (slave_ < 0) {
    *err = Errno(("open " + slave_path_).c_str());
    return false;
  }
  struct termios t;
  if (::tcgetattr(slave_, &t) != 0) {
    *err = Errno("tcgetattr");
    return false;
  }
  ::cfmakeraw(&t);
  t.c_cflag &= ~(CSIZE | PARENB | CRTSCTS);
  t.c_cflag |= CS8 | CSTOPB | CLOCAL | CREAD;
  t.c_cc[VMIN] = 1;
  t.c_cc[VTIME] = 0;
  ::cfsetispeed(&t, speed);
  ::cfsetospeed(&t, speed);
  if (::tcsetattr(slave_, TCSANOW, &t) != 0) {
    *err = Errno("tcsetattr");
    return false;
  }
  const int fl = ::fcntl(master_, F_GETFL);
  if (fl < 0 || ::fcntl(master_, F_SETFL, fl | O_NONBLOCK) != 0) {
    *err = Errno("fcntl");
    return false;
  }
  return true;
}

bool Pty::MakeLink(const std::string& path, std::string* err) {
  struct stat st;
  if (::lstat(path.c_str(), &st) == 0) {
    if (!S_ISLNK(st.st_mode)) {
      *err = path + " exists and is not a symlink; not replacing it";
      return false;
    }
    ::unlink(path.c_str());
  }
  if (::symlink(slave_path_.c_str(), path.c_str()) != 0) {
    *err = Errno(("symlink " + path).c_str());
    return false;
  }
  link_path_ = path;
  return true;
}

size_t Pty::Read(uint8_t* buf, size_t cap) {
  if (master_ < 0) return 0;
  const ssize_t n = ::read(master_, buf, cap);
  return n > 0 ? static_cast<size_t>(n) : 0;
}

size_t Pty::Write(const uint8_t* buf, size_t len) {
  if (len == 0 || master_ < 0) return 0;
  const ssize_t n = ::write(master_, buf, len);
  return n > 0 ? static_cast<size_t>(n) : 0;
}

int Pty::Unread() const {
  int n = 0;
  if (slave_ < 0) return 0;
  if (::ioctl(slave_, FIONREAD, &n) != 0) return 0;
  return n;
}

bool Pty::WaitReadable(int timeout_ms) const {
  struct pollfd p = {master_, POLLIN, 0};
  return ::poll(&p, 1, timeout_ms) > 0 && (p.revents & POLLIN);
}

}  // namespace khep::sim
