#include "khep/app/output_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace khep::app {
namespace {

// All of len bytes to fd; errno set on failure (EIO when the disk takes
// nothing and says nothing).
bool WriteAll(int fd, const char* p, size_t len) {
  while (len > 0) {
    const ssize_t n = ::write(fd, p, len);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      if (n == 0) errno = EIO;
      return false;
    }
    p += n;
    len -= static_cast<size_t>(n);
  }
  return true;
}

}  // namespace

bool OutputFile::Buf::WriteOut() {
  if (errno_value != 0 || fd < 0) {
    setp(data_, data_ + kBufferBytes);  // dropped: the file has failed
    return false;
  }
  const bool ok = WriteAll(fd, pbase(), static_cast<size_t>(pptr() - pbase()));
  if (!ok) errno_value = errno;
  setp(data_, data_ + kBufferBytes);
  return ok;
}

OutputFile::Buf::int_type OutputFile::Buf::overflow(int_type c) {
  if (!WriteOut()) return traits_type::eof();
  if (!traits_type::eq_int_type(c, traits_type::eof())) {
    *pptr() = traits_type::to_char_type(c);
    pbump(1);
  }
  return traits_type::not_eof(c);
}

bool OutputFile::Open(const std::string& path, std::string* error) {
  Close();
  path_ = path;
  buf_.errno_value = 0;
  stream_.clear();
  buf_.fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (buf_.fd < 0) {
    *error = path + ": cannot create: " + std::strerror(errno);
    return false;
  }
  return true;
}

bool OutputFile::Flush() {
  stream_.flush();
  return !failed();
}

bool OutputFile::Close() {
  if (buf_.fd < 0) return !failed();
  Flush();
  if (::close(buf_.fd) != 0 && buf_.errno_value == 0) buf_.errno_value = errno;
  buf_.fd = -1;
  return !failed();
}

std::string OutputFile::error() const {
  if (!failed()) return "";
  return path_ + ": write failed: " + std::strerror(buf_.errno_value);
}

bool WriteTextFile(const std::string& path, const std::string& text, std::string* error) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    *error = path + ": cannot create: " + std::strerror(errno);
    return false;
  }
  bool ok = WriteAll(fd, text.data(), text.size());
  int e = errno;
  if (::close(fd) != 0 && ok) {
    ok = false;
    e = errno;
  }
  if (!ok) *error = path + ": write failed: " + std::strerror(e);
  return ok;
}

}  // namespace khep::app
