#include "khep/app/run_report.hpp"

#include <cstdio>
#include <sstream>

#include "khep/pose.hpp"

namespace khep::app {

double RunReport::food_per_minute() const {
  return sim_time_s > 0 ? food_delivered / (sim_time_s / 60.0) : 0.0;
}

std::string SummaryText(const RunReport& r) {
  std::ostringstream o;
  o << "port: " << r.port << "\nbaud: " << r.baud
    << "\nprotocol: " << link::ProtocolName(r.protocol)
    << "\nrobot_constants_from: " << r.robot_source
    << "\nwheels_stopped: " << (r.wheels_stopped ? "yes" : "no") << "\n";
  if (!r.failure.empty()) o << "failure: " << r.failure << "\n";
  o << r.pipeline_text << "link: " << r.link.ToString() << "\n";
  if (r.ticks) {
    const TickFigures& t = *r.ticks;
    o << "control_ticks: " << t.ticks << " commanded " << t.commanded << " late " << t.late
      << " missed " << t.missed << " (late: command latency above " << t.late_threshold_us
      << " us, the telemetry period; missed: no command written)\n";
    auto us = [](const std::optional<uint64_t>& v) { return v ? std::to_string(*v) : "-"; };
    o << "command_latency_us: p50 " << us(t.p50_us) << " p99 " << us(t.p99_us) << " max "
      << us(t.max_us) << " (last byte of a TELEMETRY read -> its command written)\n";
  }
  if (r.log_info_text) o << "--- khepd log info\n" << *r.log_info_text;
  return o.str();
}

void WriteIrHealthJson(const IrHealthMonitor& h, JsonWriter* w) {
  uint32_t stuck = 0, dead = 0, rec = 0;
  for (int k = 0; k < kIrCount; k++) {
    stuck += h.stuck_flags(k);
    dead += h.dead_flags(k);
    rec += h.recoveries(k);
  }
  w->BeginObject();
  w->Key("stuck").UInt(stuck).Key("dead").UInt(dead).Key("recovered").UInt(rec);
  w->Key("ignored_at_end").BeginArray();
  for (int k = 0; k < kIrCount; k++) {
    if ((h.ignored_mask() >> k) & 1u) w->Int(k);
  }
  w->EndArray();
  w->Key("sensors").BeginArray();
  for (int k = 0; k < kIrCount; k++) {
    w->BeginObject()
        .Key("stuck")
        .UInt(h.stuck_flags(k))
        .Key("dead")
        .UInt(h.dead_flags(k))
        .Key("recovered")
        .UInt(h.recoveries(k))
        .Key("flagged_s")
        .Number(h.flagged_ms(k) / 1000.0, "%.3f")
        .EndObject();
  }
  w->EndArray();
  w->Key("events").BeginArray();
  for (const IrHealthEvent& e : h.events()) {
    w->BeginObject()
        .Key("t_s")
        .Number(e.t_ms / 1000.0, "%.3f")
        .Key("sensor")
        .Int(e.sensor)
        .Key("state")
        .String(IrFaultName(e.fault))
        .Key("value")
        .Int(e.value_raw)
        .EndObject();
  }
  w->EndArray();
  w->EndObject();
}

std::string SummaryJson(const RunReport& r) {
  JsonWriter w;
  w.BeginObject();
  w.Key("mode").String(NavModeName(r.mode));
  w.Key("start").String(StartKindName(r.start));
  w.Key("task").String(DriveModeName(r.task));
  w.Key("world");
  if (r.world_name) {
    w.String(*r.world_name);
  } else {
    w.Null();
  }
  w.Key("seed").Raw(r.seed_text ? *r.seed_text : std::string("null"));
  w.Key("duration_s");
  if (r.duration_s) {
    w.Number(*r.duration_s, "%.3f");
  } else {
    w.Null();
  }
  w.Key("sim_time_s").Number(r.sim_time_s, "%.3f");
  w.Key("cpu_s").Number(r.cpu_s, "%.3f");
  w.Key("map_built").Bool(r.map_built);
  w.Key("mapping");
  if (r.mapping_first) {
    // Slam's mission: mapping first (robot time), then the mission below.
    w.BeginObject().Key("budget_s").Int(r.mapping_budget_s).Key("end_s");
    if (r.mapping_end_s) {
      w.Number(*r.mapping_end_s, "%.3f").Key("reason").String(r.mapping_end_reason);
    } else {
      w.Null().Key("reason").String("still mapping at the end of the run");
    }
    w.Key("failure");
    if (r.mapping_failure.empty()) {
      w.Null();
    } else {
      w.String(r.mapping_failure);
    }
    w.EndObject();
  } else {
    w.Null();
  }
  w.Key("rounds").Int(r.rounds).Key("food_delivered").Int(r.food_delivered);
  w.Key("food_per_minute").Number(r.food_per_minute(), "%.4f");
  // One drop-off per line.
  w.Break(1).Key("dropoffs").BeginArray();
  for (const DropOffRecord& d : r.drop_offs) {
    w.Break(3)
        .BeginObject()
        .Key("t_s")
        .Number(d.t_ms / 1000.0, "%.3f")
        .Key("round")
        .Int(d.round)
        .Key("food")
        .Int(d.food)
        .Key("est_x_m")
        .Number(d.est_x_m)
        .Key("est_y_m")
        .Number(d.est_y_m)
        .Key("est_nest_error_m")
        .Number(d.est_nest_distance_m)
        .EndObject();
  }
  w.EndArray();
  if (r.has_mission) {
    // Returns to the nest (task/mission.hpp, "Returns"), one event a line.
    const task::Counters& c = r.counters;
    w.Break(1)
        .Key("returns")
        .BeginObject()
        .Key("started")
        .Int(c.returns_started)
        .Key("completed")
        .Int(c.returns_completed)
        .Key("abandoned")
        .Int(c.returns_abandoned)
        .Key("retried")
        .Int(c.returns_retried)
        .Key("retries")
        .Int(c.return_retries)
        .Key("in_progress")
        .Int(c.returns_started - c.returns_completed - c.returns_abandoned)
        .EndObject();
    w.Break(1).Key("return_events").BeginArray();
    for (const ReturnEventRecord& e : r.return_events) {
      w.Break(3)
          .BeginObject()
          .Key("t_s")
          .Number(e.t_ms / 1000.0, "%.3f")
          .Key("return")
          .Int(e.number)
          .Key("event")
          .String(e.kind)
          .EndObject();
    }
    w.EndArray();
  }
  w.Break(1)
      .Key("nest")
      .BeginObject()
      .Key("x_m")
      .Number(r.nest_x_m)
      .Key("y_m")
      .Number(r.nest_y_m)
      .Key("radius_m")
      .Number(r.nest_radius_m)
      .EndObject();
  w.Break(1)
      .Key("link")
      .BeginObject()
      .Key("frames_rx")
      .UInt(r.link.rx_frames)
      .Key("frames_tx")
      .UInt(r.link.tx_frames)
      .Key("crc_errors")
      .UInt(r.link.rx_bad_crc)
      .Key("drops")
      .UInt(r.link.rx_seq_gaps)
      .Key("errors")
      .UInt(r.link.errors())
      .Key("rx_bytes")
      .UInt(r.link.rx_bytes)
      .Key("tx_bytes")
      .UInt(r.link.tx_bytes)
      .Key("garbage_bytes")
      .UInt(r.link.garbage_bytes())
      .Key("stray_lines")
      .UInt(r.link.stock_stray)
      .Key("sessions")
      .UInt(r.link.sessions)
      .Key("resyncs")
      .UInt(r.link.resyncs)
      .Key("silences")
      .UInt(r.link.silences)
      .Key("silence_stops")
      .UInt(r.link.silence_stops)
      .Key("reopens")
      .UInt(r.link.reopens)
      .Key("down_ms")
      .UInt(r.link.down_ms_total)
      .Key("rtt_ms_median");
  if (r.rtt_median_us) {
    w.Number(*r.rtt_median_us / 1000.0, "%.3f");
  } else {
    w.Null();
  }
  w.Key("rtt_ms_mean").Number(r.link.rtt.mean_us() / 1000.0, "%.3f");
  w.EndObject();
  if (r.ticks) {
    const TickFigures& t = *r.ticks;
    auto us = [&w](const std::optional<uint64_t>& v) {
      if (v) {
        w.UInt(*v);
      } else {
        w.Null();
      }
    };
    w.Break(1).Key("ticks").BeginObject();
    w.Key("ticks").UInt(t.ticks).Key("commanded").UInt(t.commanded);
    w.Key("late").UInt(t.late).Key("missed").UInt(t.missed);
    w.Key("late_threshold_us").UInt(t.late_threshold_us);
    w.Key("latency_us_p50");
    us(t.p50_us);
    w.Key("latency_us_p99");
    us(t.p99_us);
    w.Key("latency_us_max");
    us(t.max_us);
    w.EndObject();
  }
  w.Break(1).Key("following_s").BeginArray();
  for (const auto& iv : r.following_ms) {
    w.BeginArray().Number(iv.first / 1000.0, "%.3f").Number(iv.second / 1000.0, "%.3f").EndArray();
  }
  w.EndArray();
  w.Break(1).Key("ir_health");
  if (r.ir_health) {
    WriteIrHealthJson(*r.ir_health, &w);
  } else {
    WriteIrHealthJson(IrHealthMonitor(), &w);
  }
  w.Break(1).Key("exit_code").Int(r.exit_code);
  if (!r.failure.empty()) w.Break(1).Key("failure").String(r.failure);
  w.EndObject();
  return w.text() + "\n";
}

std::string MissionText(const RunReport& r) {
  if (!r.has_mission) return "";
  std::string o;
  char b[256];
  std::snprintf(b, sizeof(b),
                "khepd: mission: %d rounds, %d food delivered, %.2f food per minute (%.1f s)\n",
                r.rounds, r.food_delivered, r.food_per_minute(), r.sim_time_s);
  o += b;
  const task::Counters& c = r.counters;
  std::snprintf(b, sizeof(b),
                "khepd: returns: %d started, %d completed, %d abandoned, %d retried (%d "
                "retries)\n",
                c.returns_started, c.returns_completed, c.returns_abandoned, c.returns_retried,
                c.return_retries);
  o += b;
  for (size_t i = 0; i < r.drop_offs.size(); i++) {
    const DropOffRecord& d = r.drop_offs[i];
    std::snprintf(b, sizeof(b),
                  "khepd: drop-off %zu: t %.2f s, round %d, %d food, estimated nest distance "
                  "%.1f mm\n",
                  i + 1, d.t_ms / 1000.0, d.round, d.food, d.est_nest_distance_m * 1e3);
    o += b;
  }
  return o;
}

}  // namespace khep::app
