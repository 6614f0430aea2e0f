// The report of one `khepd run`: what khepd knows when the run has ended
// (its configuration, the link's counters, the mission's drop-offs at the
// poses it believed, the IR health record), as summary.txt, summary.json
// and the closing lines on stdout (formats: host/app/OUTPUTS.md). Nothing
// here is scored against the simulator's ground truth: tools/eval does that
// from the run folder.
//
// Pure formatting: the caller gathers the data (commands.cpp) and writes
// the files, so a test can give a hand-made report and compare bytes.
#ifndef KHEP_HOST_APP_RUN_REPORT_HPP_
#define KHEP_HOST_APP_RUN_REPORT_HPP_

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "khep/app/json_writer.hpp"
#include "khep/app/khepd_config.hpp"
#include "khep/app/pipeline.hpp"
#include "khep/app/tick_meter.hpp"
#include "khep/link/link.hpp"
#include "khep/state/sensor_health.hpp"

namespace khep::app {

struct RunReport {
  // summary.txt's head: where and how khepd talked to the robot.
  std::string port;
  int baud = 0;
  link::Protocol protocol = link::Protocol::kAuto;  // the one the session used
  std::string robot_source;                         // Config::robot_source
  bool wheels_stopped = false;                      // the final stop confirmed
  std::string pipeline_text;                        // Pipeline::Summary() (pipeline.txt)
  std::optional<std::string> log_info_text;         // khepd log info of the .klog, if read

  NavMode mode = NavMode::kDeadReckoning;
  StartKind start = StartKind::kKnown;
  DriveMode task = DriveMode::kIdle;
  std::optional<std::string> world_name;  // none: no world
  std::optional<std::string> seed_text;   // the simulator's seed, as it wrote it
  std::optional<double> duration_s;       // --duration, if given
  double sim_time_s = 0;                  // mission time at the end
  double cpu_s = 0;                       // khepd's user + system time
  bool map_built = false;

  // --mode slam --task mission: the mapping phase before the mission
  // (Pipeline::mapping_end()); mapping_end_s none: still mapping at the end.
  bool mapping_first = false;
  int mapping_budget_s = 0;
  std::optional<double> mapping_end_s;
  std::string mapping_end_reason;
  std::string mapping_failure;  // empty: the mission started
  bool has_mission = false;     // the task was the mission (then the counters below)
  int rounds = 0;
  int food_delivered = 0;
  std::vector<DropOffRecord> drop_offs;
  task::Counters counters;                       // the mission's, at the end
  std::vector<ReturnEventRecord> return_events;  // Pipeline::return_events()
  double nest_x_m = 0, nest_y_m = 0, nest_radius_m = 0;

  link::LinkStats link;
  std::optional<double> rtt_median_us;  // RttWindow::median_us()
  std::optional<TickFigures> ticks;     // the run loop's TickMeter; none: not measured
  // Mission-time intervals [from, to) in ms in which a path was followed.
  std::vector<std::pair<uint64_t, uint64_t>> following_ms;
  const IrHealthMonitor* ir_health = nullptr;  // not owned; null: an empty record
  int exit_code = 0;
  std::string failure;  // the failed write that ended the run (file, errno text), or empty

  // Food delivered per minute of mission time (0 before any time passed).
  double food_per_minute() const;
};

// summary.txt: the head, pipeline.txt's lines, the link's counters, the
// control ticks and their command latency (when measured) and, when the
// log was read, "--- khepd log info" and its text.
std::string SummaryText(const RunReport& r);

// summary.json, one object and a final newline (keys: host/app/OUTPUTS.md).
std::string SummaryJson(const RunReport& r);

// summary.json's "ir_health" object, written as the next value of *w.
void WriteIrHealthJson(const IrHealthMonitor& h, JsonWriter* w);

// The mission's closing lines for stdout ("khepd: mission: ...", one
// "khepd: drop-off ..." per drop-off); empty without a mission.
std::string MissionText(const RunReport& r);

}  // namespace khep::app

#endif  // KHEP_HOST_APP_RUN_REPORT_HPP_
