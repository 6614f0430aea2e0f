// Pseudo-terminal helpers (posix_openpt), for tests and for `khepd run
// --sim`, where a peer plays the robot on the master side and khepd opens
// the slave path exactly like a real serial port.
#ifndef KHEP_HOST_IO_PTY_HPP_
#define KHEP_HOST_IO_PTY_HPP_

#include <cstddef>
#include <cstdint>
#include <string>

#include "khep/io/serial_port.hpp"

namespace khep::io {

// The master side of a pty pair. Move-only; the destructor closes the
// master, which hangs up whoever has the slave open (their reads get
// kClosed), just as when a USB serial adapter is unplugged.
class PtyMaster {
 public:
  PtyMaster() = default;
  ~PtyMaster();
  PtyMaster(PtyMaster&& other) noexcept;
  PtyMaster& operator=(PtyMaster&& other) noexcept;
  PtyMaster(const PtyMaster&) = delete;
  PtyMaster& operator=(const PtyMaster&) = delete;

  // Opens a new pair; the slave is configured raw 8N2 at baud. Returns kOk
  // or the failing call's error.
  IoError Open(int baud = 115200);
  void Close();
  bool is_open() const { return fd_ >= 0; }
  int fd() const { return fd_; }
  // The slave's path, e.g. /dev/pts/7; valid while the master is open.
  const std::string& slave_path() const { return slave_path_; }

  // Non-blocking read of what the slave side wrote; 0 when nothing yet (or
  // when no one has the slave open: Linux then reports EIO, which is not a
  // failure of the master).
  size_t Read(uint8_t* buf, size_t cap);
  // Writes all bytes, waiting up to timeout_ms. Returns false on timeout
  // or error.
  bool Write(const uint8_t* buf, size_t len, int timeout_ms = 1000);
  bool Write(const std::string& s, int timeout_ms = 1000) {
    return Write(reinterpret_cast<const uint8_t*>(s.data()), s.size(), timeout_ms);
  }
  // Waits up to timeout_ms for bytes from the slave side.
  bool WaitReadable(int timeout_ms) const;

 private:
  int fd_ = -1;
  std::string slave_path_;
};

}  // namespace khep::io

#endif  // KHEP_HOST_IO_PTY_HPP_
