#include "khep/app/view_frame.hpp"

#include <cmath>

#include "khep/app/json_writer.hpp"
#include "khep/view/view_server.hpp"

namespace khep::app {
namespace {

void Point(JsonWriter* w, const Point2& p) {
  w->BeginArray().Number(p.x_m, "%.4f").Number(p.y_m, "%.4f").EndArray();
}

void Points(JsonWriter* w, const std::vector<Point2>& pts) {
  w->BeginArray();
  for (const Point2& p : pts) Point(w, p);
  w->EndArray();
}

void Grid(JsonWriter* w, const mapping::MapImage* m) {
  if (!m || m->width <= 0 || m->height <= 0 ||
      m->cells.size() != static_cast<size_t>(m->width) * static_cast<size_t>(m->height)) {
    w->Null();
    return;
  }
  w->BeginObject();
  w->Key("w").Int(m->width).Key("h").Int(m->height);
  w->Key("res").Number(m->resolution_m, "%.6f");
  w->Key("ox").Number(m->origin_x_m, "%.6f").Key("oy").Number(m->origin_y_m, "%.6f");
  w->Key("cells").String(view::Base64(m->cells.data(), m->cells.size()));
  w->EndObject();
}

}  // namespace

std::string SceneJson(const Scene& s, const ViewExtras& x, const ViewFrameOptions& o) {
  JsonWriter w;
  w.BeginObject();
  w.Key("t_s").Number(s.t_ms / 1000.0, "%.3f");
  w.Key("telemetry").UInt(s.telemetry);
  w.Key("mode").String(s.nav_mode);
  w.Key("task").String(s.task);
  w.Key("state").String(s.mission_state);
  w.Key("detail").String(s.mission_detail);
  w.Key("paused").Bool(x.paused);
  w.Key("keys").UInt(x.keys);
  w.Key("food_found").Int(s.food_found);
  w.Key("food_collected").Int(s.food_collected);
  w.Key("food_delivered").Int(s.food_delivered);
  w.Key("rounds").Int(x.rounds);

  const SceneEstimate& e = s.estimate;
  w.Key("est").BeginObject();
  w.Key("x").Number(e.pose.x_m, "%.4f").Key("y").Number(e.pose.y_m, "%.4f");
  w.Key("th").Number(e.pose.theta_rad, "%.4f");
  w.Key("cov").BeginArray();
  w.Number(e.cov_xx_m2, "%.3e").Number(e.cov_xy_m2, "%.3e").Number(e.cov_yy_m2, "%.3e");
  w.EndArray();
  w.Key("sd_xy").Number(e.sd_xy_m, "%.4f").Key("sd_th").Number(e.sd_theta_rad, "%.4f");
  w.Key("confident").Bool(e.confident).Key("filter").Bool(e.from_filter);
  w.EndObject();

  // Every k-th of the scene's particles, so a page gets a bounded cloud.
  w.Key("particles").BeginArray();
  const size_t n = s.particles.size();
  const size_t stride =
      n > o.max_particles && o.max_particles > 0 ? (n + o.max_particles - 1) / o.max_particles : 1;
  for (size_t i = 0; i < n; i += stride) {
    const Pose2& p = s.particles[i].pose;
    w.Int(std::lround(p.x_m * 1000)).Int(std::lround(p.y_m * 1000));
    w.Int(std::lround(p.theta_rad * 1000));
  }
  w.EndArray();
  w.Key("particles_total").UInt(s.particles_total);

  w.Key("path");
  Points(&w, s.path);
  w.Key("corners");
  Points(&w, s.corners);
  w.Key("frontiers").BeginArray();
  for (const SceneFrontier& f : s.frontiers) {
    w.BeginObject();
    w.Key("x").Number(f.centroid.x_m, "%.4f").Key("y").Number(f.centroid.y_m, "%.4f");
    w.Key("length").Number(f.length_m, "%.3f");
    w.Key("cells").BeginArray();
    for (const Point2& c : f.cells) w.Number(c.x_m, "%.3f").Number(c.y_m, "%.3f");
    w.EndArray();
    w.EndObject();
  }
  w.EndArray();
  w.Key("food").BeginArray();
  for (const SceneFood& f : s.food) {
    w.BeginObject();
    w.Key("id").Int(f.id);
    w.Key("x").Number(f.position.x_m, "%.4f").Key("y").Number(f.position.y_m, "%.4f");
    w.Key("carried").Bool(f.carried).Key("pickups").Int(f.pickups);
    w.EndObject();
  }
  w.EndArray();
  w.Key("drops").BeginArray();
  for (const DropOffRecord& d : s.drop_offs) {
    w.BeginObject();
    w.Key("x").Number(d.est_x_m, "%.4f").Key("y").Number(d.est_y_m, "%.4f");
    w.Key("err").Number(d.est_nest_distance_m, "%.4f").Key("t_s").Number(d.t_ms / 1000.0, "%.3f");
    w.EndObject();
  }
  w.EndArray();
  w.Key("nest").BeginObject();
  w.Key("x").Number(s.nest.x_m, "%.4f").Key("y").Number(s.nest.y_m, "%.4f");
  w.Key("r").Number(s.nest_radius_m, "%.4f");
  w.EndObject();
  w.Key("start").BeginObject();
  w.Key("x").Number(s.start.x_m, "%.4f").Key("y").Number(s.start.y_m, "%.4f");
  w.Key("th").Number(s.start.theta_rad, "%.4f");
  w.EndObject();
  w.Key("beams").BeginArray();
  for (const SceneBeam& b : s.beams) {
    w.BeginObject();
    w.Key("x0").Number(b.from.x_m, "%.4f").Key("y0").Number(b.from.y_m, "%.4f");
    w.Key("x1").Number(b.to.x_m, "%.4f").Key("y1").Number(b.to.y_m, "%.4f");
    w.Key("raw").Int(b.raw).Key("hit").Bool(b.seen).Key("ignored").Bool(b.ignored);
    w.EndObject();
  }
  w.EndArray();

  w.Key("truth");
  if (x.truth) {
    w.BeginObject();
    w.Key("x").Number(x.truth->pose.x_m, "%.4f").Key("y").Number(x.truth->pose.y_m, "%.4f");
    w.Key("th").Number(x.truth->pose.theta_rad, "%.4f").Key("t_s").Number(x.truth->t_s, "%.3f");
    w.EndObject();
  } else {
    w.Null();
  }
  w.Key("link");
  if (x.link) {
    const link::LinkStats& l = *x.link;
    w.BeginObject();
    w.Key("up").Bool(x.link_up);
    w.Key("rate_hz").Number(x.telemetry_hz, "%.1f");
    w.Key("rx_frames").UInt(l.rx_frames).Key("tx_frames").UInt(l.tx_frames);
    w.Key("errors").UInt(l.errors());
    w.Key("crc_errors").UInt(l.rx_bad_crc).Key("drops").UInt(l.rx_seq_gaps);
    w.Key("garbage_bytes").UInt(l.rx_skipped);
    w.Key("sessions").UInt(l.sessions).Key("reopens").UInt(l.reopens);
    w.Key("rtt_ms");
    if (l.rtt.n) {
      w.Number(l.rtt.last_us / 1000.0, "%.3f");
    } else {
      w.Null();
    }
    w.EndObject();
  } else {
    w.Null();
  }
  if (x.cpu_percent) w.Key("cpu_pct").Number(*x.cpu_percent, "%.1f");
  if (x.replay) {
    w.Key("replay").BeginObject();
    w.Key("end_s").Number(x.replay->end_s, "%.3f");
    w.Key("speed").Number(x.replay->speed, "%.3f");
    w.Key("playing").Bool(x.replay->playing);
    w.EndObject();
  }
  w.EndObject();
  return w.text();
}

std::string MapJson(const mapping::MapImage* known, const mapping::MapImage* built,
                    uint64_t version) {
  JsonWriter w;
  w.BeginObject();
  w.Key("known");
  Grid(&w, known);
  w.Key("built");
  Grid(&w, built);
  w.Key("version").UInt(version);
  w.EndObject();
  return w.text();
}

}  // namespace khep::app
