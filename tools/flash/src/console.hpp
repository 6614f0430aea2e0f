// khep-flash's terminal output: notes, robot lines and progress, as a
// redrawn bar on a terminal and as plain lines (every 10 %) otherwise.
#ifndef KHEP_TOOLS_FLASH_CONSOLE_HPP_
#define KHEP_TOOLS_FLASH_CONSOLE_HPP_

#include <cstdint>
#include <ostream>
#include <string>

#include "khep/flash/loader.hpp"

namespace khep::flash {

// "312/619 records, 14.5/29.1 kB, 10.4 kB/s, ETA 1.5 s"; the rate and ETA
// read "--" until 50 ms have passed.
std::string FormatProgress(const Progress& p);
// "[#####.....] " followed by FormatProgress, width bar cells.
std::string FormatBar(const Progress& p, int width);

class ConsoleObserver : public Observer {
 public:
  // tty: redraw one bar line with CR (at most every 100 ms); otherwise a
  // line at each 10 % step. quiet: no notes and no progress.
  ConsoleObserver(std::ostream& out, bool tty, bool quiet) : out_(out), tty_(tty), quiet_(quiet) {}

  void OnNote(const std::string& text) override;
  void OnRobotLine(const std::string& line) override;
  void OnProgress(const Progress& p) override;
  // Ends a bar line, if one is showing.
  void Finish();

 private:
  void ClearBar();

  std::ostream& out_;
  bool tty_;
  bool quiet_;
  bool bar_shown_ = false;
  uint64_t last_draw_us_ = 0;
  int last_decile_ = -1;
  Progress last_{};
};

}  // namespace khep::flash

#endif  // KHEP_TOOLS_FLASH_CONSOLE_HPP_
