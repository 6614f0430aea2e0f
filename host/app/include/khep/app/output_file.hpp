// The files `khepd run` writes as it goes (trajectory_*.tum, estimate.csv)
// and at its end (pipeline.txt, summary.txt): every failed write is kept
// with its errno, so the run can stop the robot and say which file failed
// and why (a full disk, a file size limit), instead of a stream that turns
// bad and says nothing.
#ifndef KHEP_HOST_APP_OUTPUT_FILE_HPP_
#define KHEP_HOST_APP_OUTPUT_FILE_HPP_

#include <ostream>
#include <streambuf>
#include <string>

namespace khep::app {

// An std::ostream on a file, buffered (kBufferBytes). The first failed
// write(2) fails the file for good: failed() turns true, error() names the
// file and the errno text, and what is written after it is dropped (memory
// stays bounded).
class OutputFile {
 public:
  static constexpr size_t kBufferBytes = 4096;

  OutputFile() : stream_(&buf_) {}
  ~OutputFile() { Close(); }
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  // Creates path or truncates it. False with *error ("PATH: cannot create:
  // <errno text>") on failure.
  bool Open(const std::string& path, std::string* error);
  std::ostream& stream() { return stream_; }
  // Writes what is buffered. False once the file has failed.
  bool Flush();
  // Flush() and close(2). False once the file has failed (a failed close
  // fails it too).
  bool Close();
  bool failed() const { return buf_.errno_value != 0; }
  // "PATH: write failed: <errno text>"; empty while !failed().
  std::string error() const;
  const std::string& path() const { return path_; }

 private:
  class Buf final : public std::streambuf {
   public:
    int fd = -1;
    int errno_value = 0;  // of the first failed write or close
    Buf() { setp(data_, data_ + kBufferBytes); }
    bool WriteOut();  // the buffer to fd; false (errno_value set) on failure

   protected:
    int_type overflow(int_type c) override;
    int sync() override { return WriteOut() ? 0 : -1; }

   private:
    char data_[kBufferBytes];
  };

  Buf buf_;
  std::ostream stream_;
  std::string path_;
};

// Writes text to path in place (created or truncated). False with *error
// ("PATH: write failed: <errno text>") when the file cannot be created,
// written or closed.
bool WriteTextFile(const std::string& path, const std::string& text, std::string* error);

}  // namespace khep::app

#endif  // KHEP_HOST_APP_OUTPUT_FILE_HPP_
