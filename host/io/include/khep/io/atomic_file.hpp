// Files that a reader sees whole: the old content or the new, never a part.
#ifndef KHEP_HOST_IO_ATOMIC_FILE_HPP_
#define KHEP_HOST_IO_ATOMIC_FILE_HPP_

#include <cstdio>
#include <functional>
#include <string>

#include "khep/io/serial_port.hpp"  // IoError

namespace khep::io {

// Writes path atomically: write() fills a fresh temporary file in path's
// folder (mode 0644) and returns false on failure; the file is then flushed
// to the disk and renamed over path (rename(2) replaces it in one step). On
// any failure the temporary file is removed, path is left as it was, and the
// message names the file and what failed ("PATH: rename failed: ...").
IoError WriteFileAtomically(const std::string& path, const std::function<bool(std::FILE*)>& write);

// The same for bytes held in memory.
IoError WriteFileAtomically(const std::string& path, const std::string& data);

}  // namespace khep::io

#endif  // KHEP_HOST_IO_ATOMIC_FILE_HPP_
