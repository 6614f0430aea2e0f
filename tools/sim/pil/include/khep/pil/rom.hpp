// The word commands of the Khepera II ROM's serial-protocol mode (hardware
// sheet 8.2, 8.8), in front of the letter-command emulator: a push-style
// byte filter, no I/O, no clock.
//
//   run sloader     banner, then the S-loader (sloader.hpp) into RAM; on
//                   its end record the image is started (RomEvent::kStart)
//   sfill           the same loader, but the image is only kept in a fill
//                   buffer; "S: download terminated", back to protocol mode
//   flash E         erase the user flash (prints nothing: UNCERTAIN)
//   flash W         write the fill buffer to the user flash (prints nothing)
//   run user-flash  start the program in the user flash; "no program in
//                   flash" (our text) when it is empty
//   restart         RomEvent::kRestart: the caller re-boots the letter
//                   emulator (its banner); the flash is kept
//   list            one line per word command (the ROM prints "the command
//                   list", sheet 4; its text is UNCERTAIN)
// The meaning of flash E / W is the sheet's guess (erase, write; 8.2 step 7).
//
// Every other line, and every empty line, goes unchanged (bytes and line
// end) to the letter-command emulator through the Forward callback, which
// returns the reply bytes that emulator queued; they are appended to this
// object's output, so one queue carries everything in order. Word commands
// are recognised when the whole line, without leading or trailing blanks,
// matches (case-sensitive: "flash E" and "flash W" as NRS sends them).
//
// After RomEvent::kStart the ROM is in kRunning and consumes no more bytes:
// every later byte belongs to the started program (the caller moves it to
// the program's serial input), including any that arrived right after the
// end record.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <string>

#include "khep/pil/sloader.hpp"
#include "khep/srec.hpp"

namespace khep::pil {

enum class RomMode : uint8_t {
  kProtocol,  // letter and word commands
  kLoader,    // run sloader: loading into RAM
  kFill,      // sfill: loading into the fill buffer
  kRunning,   // a downloaded program runs; the ROM takes no bytes
};

enum class RomEvent : uint8_t {
  kNone,
  kStart,    // TakeProgram() holds the image to run (entry set)
  kRestart,  // "restart": re-boot the letter emulator (queue its banner)
};

inline constexpr char kRomNoFlashProgram[] = "no program in flash";

class Rom {
 public:
  // Gives one byte to the letter-command emulator; returns what it queued.
  using Forward = std::function<std::string(uint8_t)>;

  Rom(LoaderConfig config, Forward forward);

  // One byte from the UART receiver. Returns what the caller must do now.
  // In kRunning nothing is consumed and kNone is returned (the caller
  // should not feed the ROM then; see consumed()).
  RomEvent Feed(uint8_t byte);
  // Whether the last Feed() took its byte (false only in kRunning).
  bool consumed() const { return consumed_; }

  RomMode mode() const { return mode_; }
  // The program of the last kStart (moved out).
  srec::Image TakeProgram();
  // Back to protocol mode (a reset of the robot): the loader is abandoned,
  // the flash and fill buffer are kept.
  void Reset();

  // Output: the ROM's lines and the forwarded replies, in order.
  size_t PopTx(uint8_t* buf, size_t cap);
  size_t TxPending() const { return tx_.size(); }

  bool flash_has_program() const { return !flash_.empty(); }
  const SLoader& loader() const { return loader_; }

 private:
  RomEvent Line(bool* word);
  void Queue(const std::string& s);
  void DrainLoader();

  Forward forward_;
  SLoader loader_;
  RomMode mode_ = RomMode::kProtocol;
  bool consumed_ = true;
  std::string line_;
  bool line_overflow_ = false;
  srec::Image fill_;
  srec::Image flash_;
  srec::Image program_;
  std::deque<uint8_t> tx_;
};

}  // namespace khep::pil
