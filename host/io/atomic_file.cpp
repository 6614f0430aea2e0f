// Atomic file writes (see atomic_file.hpp).
#include "khep/io/atomic_file.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

namespace khep::io {
namespace {

IoError Failure(const std::string& file, const std::string& what, int e) {
  IoError err;
  err.kind = IoErrorKind::kOther;
  err.errno_value = e;
  err.message = file + ": " + what + (e != 0 ? std::string(": ") + std::strerror(e) : "");
  return err;
}

}  // namespace

IoError WriteFileAtomically(const std::string& path, const std::function<bool(std::FILE*)>& write) {
  // The rename would replace whatever stands at path: never a device, a
  // FIFO or a socket (as root, `--mcap /dev/full` replaced /dev/full with
  // a regular file). A folder is left to rename, which refuses it.
  struct stat st {};
  if (lstat(path.c_str(), &st) == 0 && (S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode) ||
                                        S_ISFIFO(st.st_mode) || S_ISSOCK(st.st_mode))) {
    return Failure(path, "not a regular file (a device, FIFO or socket): not replaced", 0);
  }
  std::string tmp = path + ".XXXXXX";
  const int fd = mkstemp(tmp.data());
  if (fd < 0) return Failure(path, "cannot create a temporary file beside it", errno);
  std::FILE* f = fdopen(fd, "wb");
  if (f == nullptr) {
    const int e = errno;
    close(fd);
    unlink(tmp.c_str());
    return Failure(tmp, "fdopen failed", e);
  }
  errno = 0;
  const bool written = write(f);
  const int write_errno = errno;
  const bool flushed = written && std::fflush(f) == 0 && fsync(fd) == 0;
  const int flush_errno = errno;
  const bool closed = std::fclose(f) == 0;
  if (!written || !flushed || !closed) {
    unlink(tmp.c_str());
    return Failure(path, "write failed", !written ? write_errno : flush_errno);
  }
  // mkstemp creates 0600; these are ordinary documents.
  chmod(tmp.c_str(), 0644);
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int e = errno;
    unlink(tmp.c_str());
    return Failure(path, "rename failed", e);
  }
  return IoError{};
}

IoError WriteFileAtomically(const std::string& path, const std::string& data) {
  return WriteFileAtomically(path, [&data](std::FILE* f) {
    return std::fwrite(data.data(), 1, data.size(), f) == data.size();
  });
}

}  // namespace khep::io
