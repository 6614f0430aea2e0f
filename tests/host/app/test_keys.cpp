// The food key end to end without a terminal: a press fed to the pipeline
// between two events reaches the mission (Inputs::key_press) and changes its
// outputs; the same run recorded as a .klog, with the key record at the
// press's place, replays to the identical summary; a log without key
// records replays as before; the view's pause holds the wheels. Also the RTT window behind
// summary.json's rtt_ms_median.
#include <unistd.h>

#include <cstdio>
#include <string>
#include <vector>

#include "khep/app/pipeline.hpp"
#include "khep/app/replay.hpp"
#include "khep/app/rtt_window.hpp"
#include "khep/link/protocol.hpp"
#include "khep/log/input_record.hpp"
#include "khep/log/klog.hpp"

#include "cmocka_cpp.hpp"

namespace {

using namespace khep;
using link::Record;
using link::RecordKind;

const char* const kIar = "../tools/sim/worlds/iar2016.yaml";

app::Config MissionConfig() {
  app::Config c;
  app::ResolveDefaults(&c);
  c.world_path = kIar;
  c.nav_mode = app::NavMode::kDeadReckoning;
  c.drive_mode = app::DriveMode::kMission;
  return c;
}

Record FrameRecord(const link::Message& m, uint8_t seq, uint64_t host_us) {
  link::EncodedFrame f = link::Encode(m, seq);
  Record r;
  r.kind = RecordKind::kRxFrame;
  r.host_us = host_us;
  if (std::optional<uint32_t> t = link::MessageTime(m)) {
    r.has_robot_t = true;
    r.robot_t_ms = *t;
  }
  r.data.assign(f.data(), f.data() + f.size);
  return r;
}

// A "live" run: events straight into a pipeline, the key pressed after
// TELEMETRY number key_after (none when negative), every input also written
// as the run loop logs it. Returns the pipeline's summary; *log_path the log.
std::string LiveRun(int key_after, std::string* log_path) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "/tmp/khep-keys-%d-XXXXXX", static_cast<int>(getpid()));
  int fd = mkstemp(buf);
  close(fd);
  unlink(buf);
  *log_path = buf;
  log::KlogWriter w;
  std::string err;
  if (!w.Create(*log_path, &err)) fail_msg("%s", err.c_str());

  const app::Config c = MissionConfig();
  app::Pipeline p(c, app::LoadWorldInfo(kIar));
  std::vector<link::Message> out;
  khep_hello hello = {KHEP_PROTO_VERSION, 0x0100, KHEP_SCHEMA_HASH, KHEP_BOARD_SIM,
                      KHEP_BOOT_REQUEST};
  khep_info info = {53000, 80000, 500, 127, 8, 20, 1, 5, 10, 8};
  link::SessionUp up;
  up.hello = hello;
  up.info = info;
  w.OnRecord(FrameRecord(hello, 0, 1000));
  w.OnRecord(FrameRecord(info, 1, 1100));
  w.OnRecord(link::MakeSessionUpRecord(up));
  p.OnEvent(up, &out);
  int32_t left = 0, right = 0;      // encoder counts
  int16_t v_left = 0, v_right = 0;  // last SET_SPEED, pulses per 10 ms
  for (int i = 0; i < 200; i++) {
    // The wheels turn as commanded (no physics, no walls: the point is the
    // key press, and a robot that follows its commands is not stuck).
    left += 2 * v_left;
    right += 2 * v_right;
    khep_telemetry t{};
    t.t_ms = 1000 + 20u * static_cast<uint32_t>(i);
    t.left_pulses = left;
    t.right_pulses = right;
    const uint64_t host_us = 2000u + 20000u * static_cast<uint64_t>(i);
    w.OnRecord(FrameRecord(t, static_cast<uint8_t>(2 + i), host_us));
    out.clear();
    p.OnEvent(link::Received{link::Message(t), t.t_ms, false}, &out);
    for (const link::Message& m : out) {
      if (const auto* sp = std::get_if<khep_set_speed>(&m)) {
        v_left = sp->left;
        v_right = sp->right;
      }
    }
    if (i == key_after) {
      w.OnRecord(log::MakeKeyRecord(log::kFoodKey, host_us + 5000));
      p.OnKeyPress();
    }
  }
  w.OnRecord(link::MakeShutdownRecord(link::ShutdownPhase::kBegin));
  w.Close();
  return p.Summary();
}

std::string Replayed(const std::string& path) {
  log::KlogReader r;
  std::string err;
  if (!r.Open(path, &err)) fail_msg("%s", err.c_str());
  app::Pipeline p(MissionConfig(), app::LoadWorldInfo(kIar));
  app::ReplayLogInto(std::move(r), &p);
  return p.Summary();
}

std::string Line(const std::string& text, const std::string& key) {
  size_t at = text.find("\n" + key + ": ");
  if (at == std::string::npos) return "(missing)";
  size_t end = text.find('\n', at + 1);
  return text.substr(at + 1, end - at - 1);
}

void test_key_press_reaches_mission_and_replays(void** state) {
  (void)state;
  std::string with_log, without_log;
  const std::string with = LiveRun(100, &with_log);
  const std::string without = LiveRun(-1, &without_log);
  std::printf("with key:    %s, %s, %s, %s\n", Line(with, "mission_key_presses").c_str(),
              Line(with, "pickups").c_str(), Line(with, "mission_state").c_str(),
              Line(with, "command_digest").c_str());
  std::printf("without key: %s, %s, %s, %s\n", Line(without, "mission_key_presses").c_str(),
              Line(without, "pickups").c_str(), Line(without, "mission_state").c_str(),
              Line(without, "command_digest").c_str());
  assert_string_equal(Line(with, "key_presses").c_str(), "key_presses: 1");
  assert_string_equal(Line(with, "mission_key_presses").c_str(), "mission_key_presses: 1");
  assert_string_equal(Line(without, "mission_key_presses").c_str(), "mission_key_presses: 0");
  // The press changed what the mission did (it stops to pick up), so
  // the commands differ.
  assert_string_equal(Line(with, "mission_state").c_str(), "mission_state: pick_up");
  assert_string_not_equal(Line(without, "mission_state").c_str(), "mission_state: pick_up");
  assert_string_not_equal(Line(with, "command_digest").c_str(),
                          Line(without, "command_digest").c_str());

  // Replays reproduce each run bit for bit, twice.
  assert_string_equal(Replayed(with_log).c_str(), with.c_str());
  assert_string_equal(Replayed(with_log).c_str(), with.c_str());
  assert_string_equal(Replayed(without_log).c_str(), without.c_str());
  unlink(with_log.c_str());
  unlink(without_log.c_str());
}

void test_key_press_place_matters(void** state) {
  (void)state;
  // The press given one TELEMETRY later is another run: a replay that put
  // presses anywhere but their place would be caught by the test above.
  std::string a_log, b_log;
  const std::string a = LiveRun(100, &a_log);
  const std::string b = LiveRun(101, &b_log);
  assert_string_not_equal(Line(a, "command_digest").c_str(), Line(b, "command_digest").c_str());
  assert_string_equal(Replayed(b_log).c_str(), b.c_str());
  unlink(a_log.c_str());
  unlink(b_log.c_str());
}

void test_key_press_without_mission_is_counted_only(void** state) {
  (void)state;
  app::Config c;
  app::ResolveDefaults(&c);
  c.drive_mode = app::DriveMode::kIdle;
  app::Pipeline p(c);
  p.OnKeyPress();
  assert_int_equal(p.key_presses(), 1);
  assert_string_equal(Line("\n" + p.Summary(), "key_presses").c_str(), "key_presses: 1");
}

// The view's Pause and Resume (log::kPauseKey, kResumeKey through
// OnOperatorKey): while paused every TELEMETRY gets SET_SPEED 0,0 (the
// lockstep goes on), Resume drives again, pipeline.txt counts the pause,
// and any other key is refused.
void test_pause_holds_the_wheels_and_resume_drives_again(void** state) {
  (void)state;
  const app::Config c = MissionConfig();
  app::Pipeline p(c, app::LoadWorldInfo(kIar));
  std::vector<link::Message> out;
  link::SessionUp up;
  up.hello = {KHEP_PROTO_VERSION, 0x0100, KHEP_SCHEMA_HASH, KHEP_BOARD_SIM, KHEP_BOOT_REQUEST};
  up.info = {53000, 80000, 500, 127, 8, 20, 1, 5, 10, 8};
  p.OnEvent(up, &out);
  int32_t left = 0, right = 0;
  int16_t v_left = 0, v_right = 0;
  int moving_before = 0, commands_paused = 0, moving_paused = 0, moving_after = 0;
  assert_false(p.OnOperatorKey('x'));
  for (int i = 0; i < 300; i++) {
    if (i == 100) assert_true(p.OnOperatorKey(log::kPauseKey));
    if (i == 200) assert_true(p.OnOperatorKey(log::kResumeKey));
    left += 2 * v_left;
    right += 2 * v_right;
    khep_telemetry t{};
    t.t_ms = 1000 + 20u * static_cast<uint32_t>(i);
    t.left_pulses = left;
    t.right_pulses = right;
    out.clear();
    p.OnEvent(link::Received{link::Message(t), t.t_ms, false}, &out);
    for (const link::Message& m : out) {
      const auto* sp = std::get_if<khep_set_speed>(&m);
      if (!sp) continue;
      v_left = sp->left;
      v_right = sp->right;
      const bool moving = sp->left != 0 || sp->right != 0;
      if (i < 100) moving_before += moving;
      if (i >= 100 && i < 200) commands_paused++, moving_paused += moving;
      if (i >= 200) moving_after += moving;
    }
    assert_int_equal(p.paused(), i >= 100 && i < 200);
  }
  std::printf("moving commands: %d before, %d of %d while paused, %d after\n", moving_before,
              moving_paused, commands_paused, moving_after);
  assert_true(moving_before > 0);
  assert_int_equal(commands_paused, 100);  // one per TELEMETRY
  assert_int_equal(moving_paused, 0);
  assert_true(moving_after > 0);
  assert_string_equal(Line(p.Summary(), "operator_pauses").c_str(), "operator_pauses: 1");
  // Without a pause, pipeline.txt has no such line (a nominal run's text is unchanged).
  std::string log_path;
  assert_string_equal(Line(LiveRun(-1, &log_path), "operator_pauses").c_str(), "(missing)");
  unlink(log_path.c_str());
}

void test_rtt_window_median(void** state) {
  (void)state;
  app::RttWindow w;
  link::RttStats s;
  assert_false(w.median_us().has_value());
  w.Observe(s);  // n = 0: nothing
  assert_int_equal(w.size(), 0);
  const uint64_t rtts[] = {900, 5000, 1000, 1100, 1200};
  for (uint64_t v : rtts) {
    s.Add(v);
    w.Observe(s);
    w.Observe(s);  // unchanged n: not sampled twice
  }
  assert_int_equal(w.size(), 5);
  assert_true(*w.median_us() == 1100.0);
  s.Add(800);
  w.Observe(s);
  assert_true(*w.median_us() == 1050.0);  // 800 900 1000 1100 1200 5000
  // Bounded: only the newest kCapacity samples count.
  for (size_t i = 0; i < app::RttWindow::kCapacity; i++) {
    s.Add(2000);
    w.Observe(s);
  }
  assert_int_equal(w.size(), app::RttWindow::kCapacity);
  assert_true(*w.median_us() == 2000.0);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_key_press_reaches_mission_and_replays),
      cmocka_unit_test(test_key_press_place_matters),
      cmocka_unit_test(test_key_press_without_mission_is_counted_only),
      cmocka_unit_test(test_pause_holds_the_wheels_and_resume_drives_again),
      cmocka_unit_test(test_rtt_window_median),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
