// `khepd log export LOG --mcap OUT.mcap`: a replayed run as an MCAP file
// (log/mcap_writer.hpp) with JSON messages in the Foxglove schemas, so
// Foxglove or Lichtblick open a run without ROS.
//
// The exporter watches a pipeline that a replay feeds (replay.hpp) and,
// after each event, writes what changed. Times are mission time in
// nanoseconds (log_time = publish_time = the TELEMETRY's mission time);
// the frames are "map" (the world's map frame) and "odom" (the firmware's
// odometry frame, whose origin is the world's start pose: /tf says so).
//
// Topics (schema; when):
//   /map/known   foxglove.Grid            once, at the start: the arena map,
//                                          field "occupancy" (uint8: 0 free,
//                                          100 occupied, 255 unknown)
//   /map/built   foxglove.Grid            the grid khepd builds, field
//                                          "occupancy" (0..100 = 100 p, 255
//                                          unobserved), when it changed, at
//                                          most every map_period_s, and at
//                                          the end
//   /tf          foxglove.FrameTransform  once: map -> odom (the start pose)
//   /estimate    foxglove.PoseInFrame     every TELEMETRY: the pose in use
//   /odometry    foxglove.PoseInFrame     every TELEMETRY with a firmware
//                                          pose (binary protocol), frame odom
//   /truth       foxglove.PoseInFrame     every TELEMETRY the truth track
//                                          covers (simulator runs)
//   /scene       foxglove.SceneUpdate     at scene_hz: entities "estimate"
//                                          (arrow, 2-sigma ellipse), "path"
//                                          (line, corners), "frontiers"
//                                          (a disc at each centroid, half
//                                          the frontier's length across),
//                                          "ir_beams" (one segment a sensor,
//                                          green when it sees something),
//                                          "nest", "start", "food",
//                                          "drop_offs", "truth"
//   /particles   foxglove.SceneUpdate     at particles_hz: one heading tick
//                                          a particle (an 8 mm segment from
//                                          its position; capped at
//                                          max_particles)
//   /events      foxglove.Log             mission state changes, food
//                                          found / collected, drop-offs,
//                                          operator key presses
// Every entity has a fixed id, so each update replaces the previous one.
#ifndef KHEP_HOST_APP_MCAP_EXPORT_HPP_
#define KHEP_HOST_APP_MCAP_EXPORT_HPP_

#include <cstdint>
#include <string>

#include "khep/app/pipeline.hpp"
#include "khep/app/scene.hpp"
#include "khep/app/sim_truth.hpp"
#include "khep/log/mcap_writer.hpp"

namespace khep::app {

struct McapExportOptions {
  double scene_hz = 10;          // /scene messages per second of mission time
  double particles_hz = 5;       // /particles messages per second (at scene times)
  double map_period_s = 1;       // /map/built at most this often
  uint32_t max_particles = 300;  // per /particles message
};

class McapExporter {
 public:
  // All three must outlive the exporter; truth may be null (no /truth).
  McapExporter(log::McapWriter* writer, const Pipeline* pipeline, const TruthTrack* truth,
               const McapExportOptions& options = {});

  // Schemas, channels, /map/known and /tf. Call after writer->Open().
  bool Begin();
  // After every event the pipeline was fed: poses on a new TELEMETRY,
  // scenes and the built map when due, events.
  bool AfterEvent();
  // The last scene and built map (if not yet written). Then writer->Close().
  bool Finish();

  uint64_t telemetry() const { return telemetry_; }

 private:
  bool WriteJson(uint16_t channel, const std::string& json);
  bool WritePoses();
  bool WriteScene(const Scene& s);
  bool WriteParticles(const Scene& s);
  bool WriteBuiltMap();
  bool WriteEvents(const Scene& s);
  bool Event(int level, const std::string& text);
  bool TruthAt(uint64_t t_ms, Pose2* p) const;  // false: no true pose then

  log::McapWriter* w_;
  const Pipeline* p_;
  const TruthTrack* truth_;
  McapExportOptions opt_;

  uint16_t ch_known_ = 0, ch_built_ = 0, ch_tf_ = 0, ch_estimate_ = 0, ch_odometry_ = 0,
           ch_truth_ = 0, ch_scene_ = 0, ch_particles_ = 0, ch_events_ = 0;
  uint64_t t_ns_ = 0;  // mission time of the messages being written
  uint64_t telemetry_ = 0;
  uint64_t next_scene_ms_ = 0;
  uint64_t next_particles_ms_ = 0;
  uint64_t next_map_ms_ = 0;
  uint64_t map_version_written_ = 0;
  bool map_written_ = false;
  bool scene_written_now_ = false;  // the last TELEMETRY's scene is out
  // For /events: what the last TELEMETRY showed.
  std::string last_state_ = "-";
  int last_found_ = 0, last_collected_ = 0;
  size_t last_drop_offs_ = 0;
  uint64_t last_keys_ = 0;
};

// base64 (RFC 4648, with padding) of n bytes: Foxglove's JSON encoding of
// a bytes field.
std::string Base64(const uint8_t* data, size_t n);

}  // namespace khep::app

#endif  // KHEP_HOST_APP_MCAP_EXPORT_HPP_
