// The run report of `khepd run`: summary.json, summary.txt and the closing
// mission lines from a hand-made report, byte for byte (host/app/OUTPUTS.md).
#include <cstring>
#include <string>

#include "khep/app/run_report.hpp"

#include "cmocka_cpp.hpp"

namespace {

using namespace khep;

app::RunReport MissionReport() {
  app::RunReport r;
  r.port = "/tmp/run/sim.pty";
  r.baud = 115200;
  r.protocol = link::Protocol::kBinary;
  r.robot_source = "world box.yaml";
  r.wheels_stopped = true;
  r.pipeline_text = "telemetry: 3000\n";
  r.mode = app::NavMode::kLocalise;
  r.start = app::StartKind::kKnown;
  r.task = app::DriveMode::kMission;
  r.world_name = "box";
  r.seed_text = "1";
  r.duration_s = 60.0;
  r.sim_time_s = 60.0;
  r.cpu_s = 1.25;
  r.map_built = true;
  r.has_mission = true;
  r.rounds = 2;
  r.food_delivered = 5;
  app::DropOffRecord d;
  d.t_ms = 18440;
  d.est_x_m = 0.5;
  d.est_y_m = 0.4;
  d.est_nest_distance_m = 0.002;
  d.food = 2;
  d.round = 1;
  r.drop_offs.push_back(d);
  d.t_ms = 40000;
  d.food = 3;
  d.round = 2;
  r.drop_offs.push_back(d);
  // Three returns: two dropped off (the first after one retry), one on.
  r.counters.returns_started = 3;
  r.counters.returns_completed = 2;
  r.counters.returns_retried = 1;
  r.counters.return_retries = 1;
  r.return_events = {{5000, "started", 1}, {12000, "retried", 1}, {18440, "completed", 1}};
  r.nest_x_m = 0.5;
  r.nest_y_m = 0.4;
  r.nest_radius_m = 0.1;
  r.link.rx_frames = 3001;
  r.link.tx_frames = 2999;
  r.link.rx_bad_crc = 1;
  r.link.rx_seq_gaps = 2;
  r.link.rx_bytes = 140000;
  r.link.tx_bytes = 36000;
  r.link.rx_accepted_bytes = 139985;
  r.link.sessions = 2;
  r.link.resyncs = 1;
  r.link.silences = 1;
  r.link.silence_stops = 1;
  r.link.reopens = 1;
  r.link.down_ms_total = 420;
  r.link.rtt.n = 2;
  r.link.rtt.sum_us = 500;
  r.rtt_median_us = 200.0;
  r.following_ms = {{1000, 2500}, {3000, 3020}};
  r.exit_code = 0;
  return r;
}

void test_summary_json_bytes(void** state) {
  (void)state;
  app::IrHealthMonitor health;
  app::RunReport r = MissionReport();
  r.ir_health = &health;
  const std::string sensors = "{\"stuck\": 0, \"dead\": 0, \"recovered\": 0, \"flagged_s\": 0.000}";
  std::string all_sensors;
  for (int k = 0; k < 8; k++) all_sensors += (k ? ", " : "") + sensors;
  const std::string expected =
      "{\"mode\": \"localise\", \"start\": \"known\", \"task\": \"mission\", \"world\": \"box\", "
      "\"seed\": 1, \"duration_s\": 60.000, \"sim_time_s\": 60.000, \"cpu_s\": 1.250, "
      "\"map_built\": true, \"mapping\": null, \"rounds\": 2, \"food_delivered\": 5, "
      "\"food_per_minute\": 5.0000,\n"
      " \"dropoffs\": [\n"
      "   {\"t_s\": 18.440, \"round\": 1, \"food\": 2, \"est_x_m\": 0.500000, \"est_y_m\": "
      "0.400000, \"est_nest_error_m\": 0.002000},\n"
      "   {\"t_s\": 40.000, \"round\": 2, \"food\": 3, \"est_x_m\": 0.500000, \"est_y_m\": "
      "0.400000, \"est_nest_error_m\": 0.002000}],\n"
      " \"returns\": {\"started\": 3, \"completed\": 2, \"abandoned\": 0, \"retried\": 1, "
      "\"retries\": 1, \"in_progress\": 1},\n"
      " \"return_events\": [\n"
      "   {\"t_s\": 5.000, \"return\": 1, \"event\": \"started\"},\n"
      "   {\"t_s\": 12.000, \"return\": 1, \"event\": \"retried\"},\n"
      "   {\"t_s\": 18.440, \"return\": 1, \"event\": \"completed\"}],\n"
      " \"nest\": {\"x_m\": 0.500000, \"y_m\": 0.400000, \"radius_m\": 0.100000},\n"
      " \"link\": {\"frames_rx\": 3001, \"frames_tx\": 2999, \"crc_errors\": 1, \"drops\": 2, "
      "\"errors\": 3, \"rx_bytes\": 140000, \"tx_bytes\": 36000, \"garbage_bytes\": 15, "
      "\"stray_lines\": 0, \"sessions\": 2, \"resyncs\": 1, \"silences\": 1, "
      "\"silence_stops\": 1, \"reopens\": 1, \"down_ms\": 420, \"rtt_ms_median\": 0.200, "
      "\"rtt_ms_mean\": 0.250},\n"
      " \"following_s\": [[1.000, 2.500], [3.000, 3.020]],\n"
      " \"ir_health\": {\"stuck\": 0, \"dead\": 0, \"recovered\": 0, \"ignored_at_end\": [], "
      "\"sensors\": [" +
      all_sensors +
      "], \"events\": []},\n"
      " \"exit_code\": 0}\n";
  assert_string_equal(app::SummaryJson(r).c_str(), expected.c_str());
}

void test_summary_json_without_world_or_mission(void** state) {
  (void)state;
  app::RunReport r;
  r.task = app::DriveMode::kWander;
  r.exit_code = 1;
  const std::string j = app::SummaryJson(r);
  assert_true(j.find("\"world\": null, \"seed\": null, \"duration_s\": null, \"sim_time_s\": "
                     "0.000") != std::string::npos);
  assert_true(j.find("\"food_per_minute\": 0.0000,\n \"dropoffs\": [],\n") != std::string::npos);
  assert_true(
      j.find("\"rtt_ms_median\": null, \"rtt_ms_mean\": 0.000},\n \"following_s\": [],\n") !=
      std::string::npos);
  assert_true(j.find("\n \"exit_code\": 1}\n") != std::string::npos);
  assert_string_equal(app::MissionText(r).c_str(), "");
}

// --mode slam --task mission: both phases, mapping first.
void test_summary_json_mapping(void** state) {
  (void)state;
  app::RunReport r;
  r.mode = app::NavMode::kSlam;
  r.task = app::DriveMode::kMission;
  r.mapping_first = true;
  r.mapping_budget_s = 300;
  std::string j = app::SummaryJson(r);
  assert_true(j.find("\"mapping\": {\"budget_s\": 300, \"end_s\": null, \"reason\": \"still "
                     "mapping at the end of the run\", \"failure\": null}, ") != std::string::npos);
  r.mapping_end_s = 241.5;
  r.mapping_end_reason = "exploration done: explored";
  j = app::SummaryJson(r);
  assert_true(j.find("\"mapping\": {\"budget_s\": 300, \"end_s\": 241.500, \"reason\": "
                     "\"exploration done: explored\", \"failure\": null}, ") != std::string::npos);
  r.mapping_failure = "the localiser cannot use the map slam built: no free cell";
  j = app::SummaryJson(r);
  assert_true(j.find("\"failure\": \"the localiser cannot use the map slam built: no free "
                     "cell\"}") != std::string::npos);
}

void test_summary_text_and_mission_lines(void** state) {
  (void)state;
  app::RunReport r = MissionReport();
  r.log_info_text = "frames: 6000\n";
  const std::string t = app::SummaryText(r);
  const std::string head =
      "port: /tmp/run/sim.pty\nbaud: 115200\nprotocol: binary\nrobot_constants_from: world "
      "box.yaml\nwheels_stopped: yes\ntelemetry: 3000\nlink: ";
  assert_int_equal(t.compare(0, head.size(), head), 0);
  assert_true(t.find("\n--- khepd log info\nframes: 6000\n") != std::string::npos);
  r.log_info_text.reset();
  assert_true(app::SummaryText(r).find("--- khepd log info") == std::string::npos);
  assert_string_equal(
      app::MissionText(r).c_str(),
      "khepd: mission: 2 rounds, 5 food delivered, 5.00 food per minute (60.0 s)\n"
      "khepd: returns: 3 started, 2 completed, 0 abandoned, 1 retried (1 retries)\n"
      "khepd: drop-off 1: t 18.44 s, round 1, 2 food, estimated nest distance 2.0 mm\n"
      "khepd: drop-off 2: t 40.00 s, round 2, 3 food, estimated nest distance 2.0 mm\n");
}

void test_ticks_in_json_and_text(void** state) {
  (void)state;
  app::RunReport r = MissionReport();
  app::TickFigures t;
  t.ticks = 3000;
  t.commanded = 2998;
  t.late = 3;
  t.missed = 2;
  t.late_threshold_us = 20000;
  t.p50_us = 310;
  t.p99_us = 1875;
  t.max_us = 25012;
  r.ticks = t;
  const std::string j = app::SummaryJson(r);
  assert_non_null(std::strstr(
      j.c_str(),
      "\n \"ticks\": {\"ticks\": 3000, \"commanded\": 2998, \"late\": 3, \"missed\": 2, "
      "\"late_threshold_us\": 20000, \"latency_us_p50\": 310, \"latency_us_p99\": 1875, "
      "\"latency_us_max\": 25012},\n \"following_s\""));
  const std::string text = app::SummaryText(r);
  assert_non_null(std::strstr(text.c_str(),
                              "\ncontrol_ticks: 3000 commanded 2998 late 3 missed 2 (late: command "
                              "latency above 20000 us, the telemetry period; missed: no command "
                              "written)\ncommand_latency_us: p50 310 p99 1875 max 25012 ("));
  // No commanded tick: null latencies, "-" in the text.
  r.ticks = app::TickFigures();
  r.ticks->ticks = 4;
  r.ticks->missed = 4;
  assert_non_null(std::strstr(app::SummaryJson(r).c_str(),
                              "\"latency_us_p50\": null, \"latency_us_p99\": null, "
                              "\"latency_us_max\": null}"));
  assert_non_null(
      std::strstr(app::SummaryText(r).c_str(), "command_latency_us: p50 - p99 - max - ("));
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_summary_json_bytes),
      cmocka_unit_test(test_summary_json_without_world_or_mission),
      cmocka_unit_test(test_summary_text_and_mission_lines),
      cmocka_unit_test(test_summary_json_mapping),
      cmocka_unit_test(test_ticks_in_json_and_text),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
