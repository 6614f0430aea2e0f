// The simulator's end of a pseudo-terminal: the master side, plus a held
// slave descriptor that keeps the line's settings (raw, 8N2, baud) alive
// between clients and lets the simulator see how much of its output the
// client has not read yet. Linux/POSIX (posix_openpt).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace khep::sim {

class Pty {
 public:
  Pty() = default;
  ~Pty();
  Pty(const Pty&) = delete;
  Pty& operator=(const Pty&) = delete;

  // Open a new pty and set its slave to raw 8N2 at baud (a termios rate:
  // 9600 .. 230400). Returns false with *err set on failure.
  bool Open(int baud, std::string* err);

  // Make path a symlink to the slave (replacing an old symlink, never a
  // regular file). It is removed again by the destructor.
  bool MakeLink(const std::string& path, std::string* err);

  // Closes both sides and removes the link (an unplugged cable: the
  // client's reads fail, its path vanishes). Open() and MakeLink() may
  // follow, for a replug.
  void Close();
  bool is_open() const { return master_ >= 0; }

  const std::string& slave_path() const { return slave_path_; }
  int master_fd() const { return master_; }

  // Non-blocking read of client bytes. Returns the count (0 = none).
  size_t Read(uint8_t* buf, size_t cap);
  // Non-blocking write; returns the bytes taken (0 when the pty is full).
  size_t Write(const uint8_t* buf, size_t len);
  // Bytes written by us that the client has not read yet (FIONREAD on the
  // slave). The kernel may still be moving the last write, so a 0 right
  // after a write can be early by microseconds; callers only use it as a
  // bound, never for correctness.
  int Unread() const;
  // Wait up to timeout_ms for client bytes. Returns true if some arrived.
  bool WaitReadable(int timeout_ms) const;

 private:
  int master_ = -1;
  int slave_ = -1;
  std::string slave_path_;
  std::string link_path_;
};

}  // namespace khep::sim
