#include "khep/app/commands.hpp"

#include <limits.h>
#include <stdlib.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <utility>

#include "khep/app/ir_calibrate.hpp"
#include "khep/app/khepd_config.hpp"
#include "khep/app/localisability_files.hpp"
#include "khep/app/map_file.hpp"
#include "khep/app/mcap_export.hpp"
#include "khep/app/mission_picture.hpp"
#include "khep/app/output_file.hpp"
#include "khep/app/pipeline.hpp"
#include "khep/app/replay.hpp"
#include "khep/app/replay_view.hpp"
#include "khep/app/run_loop.hpp"
#include "khep/app/run_report.hpp"
#include "khep/app/sim_process.hpp"
#include "khep/app/sim_truth.hpp"
#include "khep/app/world_info.hpp"
#include "khep/app/yaml_fields.hpp"
#include "khep/io/atomic_file.hpp"
#include "khep/link/serial_link.hpp"
#include "khep/log/export.hpp"
#include "khep/log/input_record.hpp"
#include "khep/log/klog.hpp"
#include "khep/log/log_summary.hpp"
#include "khep/log/mcap_writer.hpp"
#include "khep/log/replay_link.hpp"
#include "khep/mapping/map_io.hpp"
#include "khep/mapping/png_render.hpp"

namespace khep::app {
namespace {

bool MakeDirs(const std::string& path, std::string* error) {
  std::string cur;
  std::stringstream ss(path);
  std::string part;
  if (!path.empty() && path[0] == '/') cur = "/";
  while (std::getline(ss, part, '/')) {
    if (part.empty()) continue;
    cur += part + "/";
    if (mkdir(cur.c_str(), 0755) != 0 && errno != EEXIST) {
      *error = "cannot create " + cur + ": " + std::strerror(errno);
      return false;
    }
  }
  struct stat st;
  if (stat(path.c_str(), &st) != 0 || !S_ISDIR(st.st_mode)) {
    *error = path + " is not a directory";
    return false;
  }
  return true;
}

bool FileExists(const std::string& p) {
  struct stat st;
  return stat(p.c_str(), &st) == 0;
}

std::string Fixed3(double v) {
  char b[64];
  std::snprintf(b, sizeof(b), "%.3f", v);
  return b;
}

std::string DefaultOutDir() {
  char buf[64];
  std::time_t now = std::time(nullptr);
  std::strftime(buf, sizeof(buf), "khepd-run-%Y%m%d-%H%M%S", std::localtime(&now));
  return buf;
}

// The per-TELEMETRY files: same headers in run and replay, so their bytes
// compare. Each keeps its first failed write (OutputFile).
struct TrajectoryFiles {
  OutputFile host;
  OutputFile firmware;
  OutputFile estimate;
  OutputFile csv;
  bool Open(const std::string& dir, std::string* error) {
    if (!host.Open(dir + "/trajectory_host.tum", error) ||
        !firmware.Open(dir + "/trajectory_firmware.tum", error) ||
        !estimate.Open(dir + "/trajectory_estimate.tum", error) ||
        !csv.Open(dir + "/estimate.csv", error)) {
      return false;
    }
    host.stream() << "# khepd host dead reckoning, map frame (from the start pose), mission "
                     "time: t x y z qx qy qz qw\n";
    firmware.stream()
        << "# khepd firmware pose (TELEMETRY), odometry frame, mission time: t x y z qx qy qz qw\n";
    estimate.stream() << "# khepd pose in use (localiser estimate or dead reckoning), map frame, "
                         "mission time: t x y z qx qy qz qw\n";
    csv.stream() << "t_s,x_m,y_m,theta_rad,sd_xy_m,sd_theta_rad,particles,confident,stage,modes\n";
    return true;
  }
  void Attach(Pipeline* p) {
    p->set_trajectory_outputs(&host.stream(), &firmware.stream());
    p->set_estimate_outputs(&estimate.stream(), &csv.stream());
  }
  // The first failed file's message, or empty.
  std::string Failure() const {
    for (const OutputFile* f : {&host, &firmware, &estimate, &csv}) {
      if (f->failed()) return f->error();
    }
    return "";
  }
  // Writes and closes all four; the first failure's message, or empty.
  std::string Close() {
    for (OutputFile* f : {&host, &firmware, &estimate, &csv}) f->Close();
    return Failure();
  }
  // Calls outcome(file name, written whole) for each of the four.
  template <typename F>
  void Outcomes(F outcome) const {
    for (const OutputFile* f : {&host, &firmware, &estimate, &csv})
      outcome(f->path().substr(f->path().find_last_of('/') + 1), !f->failed());
  }
  void Flush() {
    host.Flush();
    firmware.Flush();
    estimate.Flush();
    csv.Flush();
  }
};

bool WriteText(const std::string& path, const std::string& text) {
  std::string error;
  return WriteTextFile(path, text, &error);
}

// Config from the first kConfig record of a log, if any.
bool ConfigFromLog(log::KlogReader& reader, Config* c) {
  reader.Rewind();
  bool found = false;
  while (std::optional<link::Record> r = reader.Next()) {
    if (link::EventTypeOf(*r) == link::EventType::kConfig) {
      LoadConfigText(link::EventText(*r), reader.path() + " (stored config)", c);
      found = true;
      break;
    }
  }
  reader.Rewind();
  return found;
}

bool OpenLog(const std::string& path, log::KlogReader* reader) {
  std::string error;
  if (!reader->Open(path, &error)) {
    std::cerr << "khepd: " << error << "\n";
    return false;
  }
  return true;
}

// The damage report of a log on stderr, printed the same by replay, log
// info and log export, and the exit code it leaves: code, or 1 for a
// damaged log unless allow_damage.
int ReportDamage(const std::string& path, const log::KlogDamage& damage, bool allow_damage,
                 int code) {
  const std::string text = log::FormatDamage("khepd", path, damage);
  if (text.empty()) return code;
  std::cerr << text;
  if (allow_damage) return code;
  std::cerr << "khepd: " << path
            << ": exit 1 for the damage (outputs hold the whole records; --allow-damage "
               "accepts it)\n";
  return code == kExitOk ? kExitFailure : code;
}

std::string AbsolutePath(const std::string& p) {
  char buf[PATH_MAX];
  if (realpath(p.c_str(), buf)) return buf;
  return p;
}

std::string DirName(const std::string& p) {
  size_t s = p.find_last_of('/');
  return s == std::string::npos ? std::string(".") : p.substr(0, s);
}

// The world a stored or resolved configuration names (no world: empty),
// with the map file it names in place of the world's map.
WorldInfo WorldFor(const Config& c) {
  WorldInfo w = c.world_path.empty() ? WorldInfo() : LoadWorldInfo(c.world_path);
  UseMapFile(c, &w);
  return w;
}

// map.yaml + map.pgm and map.png of the grid the pipeline built. False
// (nothing written) when it holds no observed cell.
bool WriteMapFiles(const std::string& dir, const Pipeline& p, std::string* error) {
  const mapping::OccupancyGrid* g = p.grid();
  if (!g || g->KnownBounds().empty()) return false;
  try {
    mapping::OccupancyGrid::ImageOptions opt;
    const mapping::MapImage img = g->ToMapImage(opt);
    mapping::SaveMapYaml(dir + "/map.yaml", img);
    std::vector<mapping::PngMark> marks;
    const WorldInfo& w = p.world();
    if (!w.path.empty()) {
      mapping::PngMark nest;
      nest.x_m = w.nest_x_m;
      nest.y_m = w.nest_y_m;
      nest.radius_px = 2;
      nest.r = 0;
      nest.g = 160;
      nest.b = 0;
      marks.push_back(nest);
    }
    for (const DropOffRecord& d : p.drop_offs()) {
      mapping::PngMark m;
      m.x_m = d.est_x_m;
      m.y_m = d.est_y_m;
      m.radius_px = 1;
      marks.push_back(m);
    }
    mapping::WriteMapPng(dir + "/map.png", img, marks, 2);
  } catch (const std::exception& e) {
    *error = e.what();
    return false;
  }
  return true;
}

// mission.png and mission.svg of a run or replay whose outputs are in dir
// (sim_dir: the simulator's folder, or empty). Notes on files that could not
// be read are printed; false with *error when a picture was not written.
bool WritePicture(const std::string& dir, const Pipeline& p, const Pipeline& mapper,
                  const std::string& sim_dir, std::string* error) {
  PictureSources src;
  src.estimate_tum = dir + "/trajectory_estimate.tum";
  src.sim_dir = sim_dir;
  std::vector<std::string> notes;
  const MissionPicture pic = GatherMissionPicture(p, mapper, src, &notes);
  for (const std::string& n : notes) std::cerr << "khepd: mission picture: " << n << "\n";
  return WriteMissionPicture(dir, pic, error);
}

// "K: V" from the first line of a simple YAML file that has key K.
std::optional<std::string> YamlScalar(const std::string& path, const std::string& key) {
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.compare(0, key.size() + 2, key + ": ") == 0) return line.substr(key.size() + 2);
  }
  return std::nullopt;
}

// "T:X,Y,TH" with numbers; the simulator checks the pose against its map.
bool ValidKidnap(const std::string& s) {
  double t, x, y, th;
  char tail;
  char word[8];
  if (std::sscanf(s.c_str(), "%lf:%7[a-z]%c", &t, word, &tail) == 2 &&
      std::string(word) == "random") {
    return t >= 0 && std::isfinite(t);  // khep-sim draws the place (tools/sim kidnap.hpp)
  }
  return std::sscanf(s.c_str(), "%lf:%lf,%lf,%lf%c", &t, &x, &y, &th, &tail) == 4 && t >= 0 &&
         std::isfinite(t) && std::isfinite(x) && std::isfinite(y) && std::isfinite(th);
}

// The run's navigation settings from the command line, the config file and
// the world. Throws ConfigError.
void ResolveNavigation(const RunOptions& o, const WorldInfo& world, Config* c) {
  if (o.mode) {
    std::optional<NavMode> m = ParseNavMode(*o.mode);
    if (!m) {
      throw ConfigError(std::string("--mode: expected ") + NavModeChoices() + ", got '" + *o.mode +
                        "'");
    }
    c->nav_mode = *m;
  } else if (!c->nav_mode_set) {
    c->nav_mode = world.has_map ? NavMode::kLocalise : NavMode::kDeadReckoning;
  }
  if (o.start) {
    std::optional<StartKind> k = ParseStartKind(*o.start);
    if (!k) throw ConfigError("--start: expected known or unknown, got '" + *o.start + "'");
    c->start = *k;
  }
  if (o.task) {
    std::optional<DriveMode> d = ParseDriveMode(*o.task);
    if (!d || (*d == DriveMode::kCalibrate && !o.calibrate))
      throw ConfigError("--task: expected mission, explore, wander or idle, got '" + *o.task + "'" +
                        (d ? " (the IR calibration is khepd calibrate)" : ""));
    c->drive_mode = *d;
  } else if (!c->drive_mode_set) {
    // SLAM maps the arena itself, exploring it; --task mission maps first,
    // then collects food on the map it built.
    if (c->nav_mode == NavMode::kSlam) {
      c->drive_mode = DriveMode::kExplore;
    } else {
      c->drive_mode = world.has_map ? DriveMode::kMission : DriveMode::kWander;
    }
  }
  const bool slam_mission = c->nav_mode == NavMode::kSlam && c->drive_mode == DriveMode::kMission;
  if (!o.map_time.empty()) {
    if (!slam_mission)
      throw ConfigError(
          "--map-time: the mapping time of --mode slam --task mission, not of --mode " +
          std::string(NavModeName(c->nav_mode)) + " --task " + DriveModeName(c->drive_mode));
    c->slam_map_time_s = ParseMapTimeS(o.map_time);
  }
  if (slam_mission && !c->map_path.empty())
    throw ConfigError("--map " + c->map_path +
                      ": --mode slam --task mission runs the mission on the map it builds; give "
                      "--mode localise to use this one");
  if (c->nav_mode == NavMode::kMapOnly && !o.sim) {
    throw ConfigError("--mode map-only maps from the simulator's true poses: it needs --sim");
  }
  for (int k : o.dead_sensors) {
    if (k < 0 || k > 7)
      throw ConfigError("--dead-sensor: " + std::to_string(k) + " is not an IR sensor (0..7)");
  }
  for (int k : o.stuck_sensors) {
    if (k < 0 || k > 7)
      throw ConfigError("--stuck-sensor: " + std::to_string(k) + " is not an IR sensor (0..7)");
  }
  for (const std::string& k : o.kidnaps) {
    if (!ValidKidnap(k))
      throw ConfigError("--kidnap: '" + k +
                        "' is not T:X,Y,THETA (seconds, metres, radians) or T:random");
  }
  if (o.calibrate) {
    // Expected ranges come from the map at the dead-reckoned pose: the
    // localiser would fit the readings to the model being calibrated.
    if (o.mode || o.start || o.task)
      throw ConfigError(
          "khepd calibrate: no --mode, --start or --task (it drives its own routine)");
    c->drive_mode = DriveMode::kCalibrate;
    c->nav_mode = NavMode::kDeadReckoning;
    c->start = StartKind::kKnown;
  }
  c->world_path = world.path.empty() ? std::string() : AbsolutePath(world.path);
}

// What `khepd run --resume DIR` continues: the killed run's log, read to
// its last whole record, and (with --sim) where its simulated robot was.
struct ResumePoint {
  log::KlogReader reader;     // rewound, for the replay
  uint64_t whole_bytes = 0;   // the end of its last whole record
  uint64_t last_host_us = 0;  // host time of its last record
  uint64_t records = 0;
  std::string sim_dir;       // the newest simulator output folder in DIR (sim, sim.1, ...)
  std::string next_sim_dir;  // the new simulator's
};

// Reads DIR/khepd.klog for --resume. False (the reason printed) when there
// is nothing to continue: no log, or a run that ended by itself (its
// shutdown mark ends every replay, so records after it would never replay).
bool LoadResumePoint(const std::string& dir, ResumePoint* r) {
  const std::string path = dir + "/khepd.klog";
  if (!OpenLog(path, &r->reader)) return false;
  while (std::optional<link::Record> rec = r->reader.Next()) {
    if (link::ShutdownPhaseOf(*rec) == link::ShutdownPhase::kBegin) {
      std::cerr << "khepd: --resume: " << path
                << " ended with a shutdown (the run was not killed); start a new run instead\n";
      return false;
    }
    r->whole_bytes = r->reader.offset();
    r->last_host_us = rec->host_us;
    r->records++;
  }
  if (r->records == 0) {
    std::cerr << "khepd: --resume: " << path << " holds no record to continue\n";
    return false;
  }
  r->reader.Rewind();
  r->sim_dir = dir + "/sim";
  for (int k = 1;; k++) {
    const std::string d = dir + "/sim." + std::to_string(k);
    if (!FileExists(d)) {
      r->next_sim_dir = d;
      break;
    }
    r->sim_dir = d;
  }
  return true;
}

// The simulated robot's true pose when the previous segment's simulator
// ended, as --kidnap 0:X,Y,THETA for the new one. False (printed) without.
bool ResumeSimPose(const ResumePoint& r, std::string* kidnap) {
  TruthTrack truth;
  std::string error;
  TruePose p;
  if (!truth.Load(r.sim_dir + "/trajectory.tum", &error) || !truth.At(truth.end_s(), &p)) {
    std::cerr << "khepd: --resume --sim: no true pose to start the simulator from ("
              << (error.empty() ? r.sim_dir + "/trajectory.tum is empty" : error) << ")\n";
    return false;
  }
  char b[96];
  std::snprintf(b, sizeof(b), "0:%.4f,%.4f,%.4f", p.x_m, p.y_m, p.theta_rad);
  *kidnap = b;
  return true;
}

// The largest klog a run reads back for summary.txt's "khepd log info".
constexpr uint64_t kRunLogInfoMaxBytes = uint64_t{64} << 20;

// The lines khep-sim's log ends with, at most max_lines of at most 300
// characters each (a log is the child's: its size is not khepd's to trust).
std::vector<std::string> LastLogLines(const std::string& path, size_t max_lines) {
  // Only the file's last 16 kB are read: a simulator's log can be long, and
  // a line (of a robot that printed garbage) as long as the file.
  constexpr std::streamoff kTailBytes = 16 * 1024;
  std::ifstream f(path, std::ios::binary | std::ios::ate);
  std::vector<std::string> lines;
  if (!f) return lines;
  const std::streamoff size = f.tellg();
  f.seekg(size > kTailBytes ? size - kTailBytes : 0);
  std::string line;
  bool first = size > kTailBytes;  // the first line read may be cut: skip it
  while (std::getline(f, line)) {
    if (std::exchange(first, false) || line.empty()) continue;
    if (line.size() > 300) line = line.substr(0, 300) + "...";
    lines.push_back(line);
    if (lines.size() > max_lines) lines.erase(lines.begin());
  }
  return lines;
}

// Starts khep-sim for `khepd run --sim` on the pseudo-terminal link_path and
// waits for it. kExitOk, or (the reason printed) kExitUsage when khep-sim
// refused its input (its exit 2: a bad world or option, its own message
// repeated here), else kExitFailure.
int StartSimulator(const RunOptions& o, const Config& config, const std::string& world_file,
                   const std::string& out, const std::string& link_path, SimProcess* sim,
                   const ResumePoint* resume) {
  const std::string exe = SimProcess::Find();
  if (exe.empty()) {
    std::cerr << "khepd: khep-sim not found (build it, e.g. cmake --build build/host "
                 "--target khep-sim, or set KHEP_SIM to its path)\n";
    return kExitFailure;
  }
  SimLaunch l;
  l.world_file = world_file;
  l.link_path = link_path;
  l.out_dir = out + "/sim";
  l.fast = o.fast;
  // The mission (and explore) answers every TELEMETRY, but planning and the localiser
  // take up to a few tens of ms now and then, and baseline-2016's rebuild
  // of the localiser on its own map some hundreds (khep-sim's default wait
  // is 5 ms): waiting for the answer (up to 10 s of wall time) keeps the
  // run in exact lockstep, so a seed reproduces its run whatever the
  // machine's load. No cost otherwise.
  l.wait_for_answers =
      (config.drive_mode == DriveMode::kMission || config.drive_mode == DriveMode::kCalibrate ||
       config.drive_mode == DriveMode::kExplore) &&
      config.protocol != link::Protocol::kStock;
  l.seed = o.seed;
  l.kidnaps = o.kidnaps;
  l.dead_sensors = o.dead_sensors;
  l.stuck_sensors = o.stuck_sensors;
  l.link_faults = o.link_faults;
  l.robot_file = o.sim_robot;
  l.stock = config.protocol == link::Protocol::kStock;
  l.baud = config.baud;
  std::string sim_log = out + "/khep-sim.log";
  if (resume) {
    // The robot where it was (khep-sim's lamps stay lit after a visit, so
    // nothing else of its world changed); the new ground truth beside the
    // old one, whose log moves into its folder.
    std::string kidnap;
    if (!ResumeSimPose(*resume, &kidnap)) return kExitFailure;
    l.kidnaps = {kidnap};
    l.out_dir = resume->next_sim_dir;
    if (!l.seed) {
      if (std::optional<std::string> seed = YamlScalar(resume->sim_dir + "/params.yaml", "seed"))
        l.seed = std::strtoull(seed->c_str(), nullptr, 10);
    }
    // The same simulated robot as before the kill.
    if (l.robot_file.empty()) {
      if (std::optional<std::string> r = YamlScalar(resume->sim_dir + "/params.yaml", "robot_file"))
        l.robot_file = *r;
    }
    if (FileExists(sim_log))
      std::rename(sim_log.c_str(), (resume->sim_dir + "/khep-sim.log").c_str());
    sim_log = resume->next_sim_dir + ".log";
  }
  // A link left by a simulator that was killed would look ready at once.
  ::unlink(link_path.c_str());
  std::string error;
  if (!sim->Start(exe, SimArguments(l), sim_log, &error) ||
      !sim->WaitForPath(link_path, 10000, &error)) {
    if (sim->how_it_ended() == "exit 2") {
      for (const std::string& line : LastLogLines(sim_log, 3)) std::cerr << line << "\n";
      std::cerr << "khepd: khep-sim refused its input (see " << sim_log << ")\n";
      return kExitUsage;
    }
    std::cerr << "khepd: " << error << " (see " << sim_log << ")\n";
    return kExitFailure;
  }
  return kExitOk;
}

// The calibration file of a finished routine (ir_model_config.hpp).
std::string CalibrationText(const IrCalibrationRoutine& cal, const Config& config,
                            const WorldInfo& world, uint64_t t_ms) {
  const std::vector<IrSensorFit> fits = cal.Fit();
  std::vector<localisation::IrSensorCalibration> sensors;
  std::vector<std::string> extra;
  char buf[160];
  for (const IrSensorFit& f : fits) {
    sensors.push_back(f.cal);
    std::snprintf(buf, sizeof buf, ", samples: %u, near_samples: %u, rms_misfit_raw: %.1f",
                  f.far_samples + f.near_samples, f.near_samples, f.rms_misfit_raw);
    extra.push_back(buf);
  }
  std::ostringstream top;
  std::string quoted = "\"";
  for (char ch : world.path) {
    if (ch == '"' || ch == '\\') quoted += '\\';
    quoted += static_cast<unsigned char>(ch) < 0x20 ? '?' : ch;
  }
  top << "world: " << quoted << "\"\n";
  std::snprintf(buf, sizeof buf, "start: {x_m: %.4f, y_m: %.4f, theta_rad: %.4f}\n",
                world.start_x_m, world.start_y_m, world.start_theta_rad);
  top << buf;
  std::snprintf(buf, sizeof buf, "cone_deg: %.3f\nrays: %d\nrobot_time_s: %.3f\n",
                config.ir_model.cone_deg, config.ir_model.rays, t_ms / 1000.0);
  top << buf;
  top << "curve_mm_raw: "
      << yaml_fields::CurveMmRaw(config.ir_model.curve,
                                 [](const mapping::IrCurvePoint& q) { return q.raw; })
      << "\n";
  const std::string comment =
      "# khepd calibrate: each IR sensor's far-field floor (counts), gain and curve exponent\n"
      "# against the curve below (host/app/include/khep/app/ir_model_config.hpp). Read by\n"
      "# khepd run --ir-calibration FILE. samples: readings used; near_samples: those of the\n"
      "# gain fit (a wall in view); rms_misfit_raw: the fitted model against them.\n";
  return IrCalibrationYaml(comment, sensors, extra, top.str());
}

std::string CalibrationSummary(const IrCalibrationRoutine& cal) {
  std::ostringstream o;
  char buf[400];
  const std::vector<IrSensorFit> fits = cal.Fit();
  for (size_t j = 0; j < fits.size(); j++) {
    const IrSensorFit& f = fits[j];
    std::snprintf(buf, sizeof buf,
                  "khepd: IR sensor %zu: floor %d counts%s, gain %.3f%s, curve exponent %.3f%s, "
                  "%u readings with a wall in view, rms misfit %.1f counts\n",
                  j, f.cal.floor_raw, f.floor_fitted ? "" : " (default: too few far readings)",
                  f.cal.gain_q16 / 65536.0, f.gain_fitted ? "" : " (default: too few readings)",
                  f.cal.exponent_q16 / 65536.0, f.exponent_fitted ? "" : " (default)",
                  f.near_samples, f.rms_misfit_raw);
    o << buf;
  }
  return o.str();
}

// The outputs of a run that has ended (the link closed, the log complete,
// the simulator stopped): map-only's post-pass, the map, pipeline.txt, the
// report (summary.txt, summary.json) and the closing lines on stdout.
// Every file that cannot be written is named with its errno text and makes
// the exit code 1 (the wheels were stopped by the loop already). Returns
// the run's exit code (loop.exit_code, or 1 on a failed write).
int WriteRunOutputs(const RunOptions& o, const Config& config, const WorldInfo& world,
                    const Pipeline& pipeline, const link::SerialLink& link,
                    const log::KlogWriter& writer, const TrajectoryFiles& traj,
                    const RunLoopResult& loop, const std::string& out, const std::string& port,
                    uint64_t duration_ms) {
  const std::string log_path = out + "/khepd.klog";
  std::string error;
  int exit_code = loop.exit_code;
  std::string failure = loop.failure;
  auto write_failed = [&](const std::string& what) {
    std::cerr << "khepd: " << what << "\n";
    if (failure.empty()) failure = what;
    exit_code = kExitFailure;
  };
  // What the closing line lists: the files written whole, and apart those
  // that are not (a full disk stops a run with some files cut or missing).
  std::vector<std::string> written;
  std::vector<std::string> not_written;
  auto outcome = [&](const std::string& name, bool ok) {
    (ok ? written : not_written).push_back(name);
  };
  outcome("khepd.klog", !writer.failed());
  traj.Outcomes(outcome);
  if (const IrCalibrationRoutine* cal = pipeline.calibration()) {
    const std::string path =
        o.calibration_out.empty() ? out + "/ir_calibration.yaml" : o.calibration_out;
    if (!cal->done()) {
      write_failed("the IR calibration routine did not end (" + std::string(cal->phase_name()) +
                   "): " + path + " not written");
      outcome(path, false);
    } else {
      const std::string text = CalibrationText(*cal, config, world, pipeline.mission_t_ms());
      const io::IoError e = io::WriteFileAtomically(path, text);
      if (!e.ok()) write_failed("IR calibration not saved: " + e.message);
      outcome(path, e.ok());
      std::cout << CalibrationSummary(*cal);
      if (e.ok())
        std::cout << "khepd: IR calibration in " << path << " (use: khepd run --ir-calibration "
                  << path << ")\n";
    }
  }
  // Map-only: the map from the true poses, now that they are on disk: the
  // log replayed through the same pipeline with the truth beside it (the
  // decisions, and so every other output, are the run's).
  TruthTrack truth;
  std::unique_ptr<Pipeline> post;
  const Pipeline* mapper = &pipeline;
  if (config.nav_mode == NavMode::kMapOnly) {
    std::string terr;
    log::KlogReader r;
    if (!truth.Load(out + "/sim/trajectory.tum", &terr) || truth.empty()) {
      std::cerr << "khepd: no ground truth: " << terr << "\n";
    } else if (r.Open(log_path, &error)) {
      post = std::make_unique<Pipeline>(config, world);
      post->set_truth(&truth);
      ReplayLogInto(std::move(r), post.get());
      mapper = post.get();
    }
  }
  std::string map_error;
  const bool map_built = WriteMapFiles(out, *mapper, &map_error);
  if (!map_error.empty()) write_failed("map not saved: " + map_error);
  if (map_built || !map_error.empty()) outcome("map.yaml, map.pgm, map.png", map_error.empty());
  // Written by the run loop at the switch, each file renamed into place whole.
  if (const MappingEnd* m = pipeline.mapping_end(); m && m->failure.empty())
    outcome("slam_map.yaml, slam_map.pgm",
            FileExists(out + "/slam_map.yaml") && FileExists(out + "/slam_map.pgm"));
  if (const localisation::Localisability* layer = pipeline.localisability()) {
    std::string layer_error;
    const bool layer_ok = WriteLocalisabilityFiles(out, *layer, &layer_error);
    if (!layer_ok) write_failed("localisability layer not saved: " + layer_error);
    outcome("localisability.pgm, localisability.yaml", layer_ok);
  }
  // A resumed run's truth is split over sim, sim.1, ...: only a whole one is drawn.
  const bool whole_truth = o.sim && !FileExists(out + "/sim.1");
  const bool picture =
      WritePicture(out, pipeline, *mapper, whole_truth ? out + "/sim" : "", &error);
  if (!picture) write_failed("mission picture not saved: " + error);
  // Named first: the file to open first.
  std::vector<std::string>& pictures = picture ? written : not_written;
  pictures.insert(pictures.begin(), "mission.png, mission.svg");

  // Map-only: the post-pass is the run with its map (same decisions), so
  // its summary is the one a replay reproduces.
  RunReport report;
  report.pipeline_text = mapper->Summary();
  bool ok = WriteTextFile(out + "/pipeline.txt", report.pipeline_text, &error);
  if (!ok) write_failed(error);
  outcome("pipeline.txt", ok);
  report.port = port;
  report.baud = config.baud;
  report.protocol = link.protocol();
  report.robot_source = config.robot_source;
  report.wheels_stopped = loop.wheels_stopped;
  report.failure = failure;
  report.link = link.stats();
  report.ticks = loop.ticks;
  // The log's own summary, read back from the file. The reader holds the
  // whole file, so a long run's (an 8 h run logs about 190 MB) is left to
  // `khepd log info`, and khepd's memory stays bounded whatever the run's
  // length.
  struct stat log_st {};
  if (::stat(log_path.c_str(), &log_st) == 0 &&
      static_cast<uint64_t>(log_st.st_size) > kRunLogInfoMaxBytes) {
    report.log_info_text = "(not read back: " + log_path + " is " +
                           std::to_string(log_st.st_size / (1024 * 1024)) + " MiB, over " +
                           std::to_string(kRunLogInfoMaxBytes / (1024 * 1024)) +
                           " MiB; run khepd log info on it)\n";
  } else {
    log::KlogReader reader;
    if (reader.Open(log_path, &error))
      report.log_info_text = log::FormatSummary(log::Summarise(reader));
  }
  ok = WriteTextFile(out + "/summary.txt", SummaryText(report), &error);
  if (!ok) write_failed(error);
  outcome("summary.txt", ok);

  report.mode = config.nav_mode;
  report.start = config.start;
  report.task = config.drive_mode;
  if (!world.path.empty()) report.world_name = world.name;
  if (o.sim) report.seed_text = YamlScalar(out + "/sim/params.yaml", "seed");
  if (duration_ms) report.duration_s = duration_ms / 1000.0;
  report.sim_time_s = static_cast<double>(pipeline.mission_t_ms()) / 1000.0;
  report.map_built = map_built;
  report.mapping_first =
      config.nav_mode == NavMode::kSlam && config.drive_mode == DriveMode::kMission;
  report.mapping_budget_s = config.slam_map_time_s;
  if (const MappingEnd* m = pipeline.mapping_end()) {
    report.mapping_end_s = m->t_ms / 1000.0;
    report.mapping_end_reason = m->reason;
    report.mapping_failure = m->failure;
  }
  if (const task::Mission* mission = pipeline.mission()) {
    report.has_mission = true;
    report.rounds = mission->counters().rounds;
    report.food_delivered = mission->counters().food_delivered;
    report.counters = mission->counters();
  }
  report.drop_offs = pipeline.drop_offs();
  report.return_events = pipeline.return_events();
  report.nest_x_m = world.nest_x_m;
  report.nest_y_m = world.nest_y_m;
  report.nest_radius_m = world.nest_radius_m;
  report.rtt_median_us = loop.rtt_median_us;
  report.following_ms = pipeline.following();
  report.ir_health = &pipeline.ir_health();
  struct rusage ru;
  getrusage(RUSAGE_SELF, &ru);
  report.cpu_s = ru.ru_utime.tv_sec + ru.ru_utime.tv_usec * 1e-6 + ru.ru_stime.tv_sec +
                 ru.ru_stime.tv_usec * 1e-6;
  report.exit_code = exit_code;
  report.failure = failure;
  // A reader sees the old file or the whole new one.
  const io::IoError json_error =
      io::WriteFileAtomically(out + "/summary.json", SummaryJson(report));
  if (!json_error.ok()) write_failed("summary not saved: " + json_error.message);
  outcome("summary.json", json_error.ok());
  if (o.sim) outcome("sim/", true);

  std::cout << report.pipeline_text << MissionText(report);
  auto join = [](const std::vector<std::string>& names) {
    std::string s;
    for (const std::string& n : names) s += (s.empty() ? "" : ", ") + n;
    return s;
  };
  std::cout << "khepd: outputs in " << out << ": " << join(written) << "\n";
  if (!not_written.empty())
    std::cout << "khepd: not written (or not whole): " << join(not_written) << "\n";
  // khepd knows only its estimate; the truth is the scorer's (tools/eval).
  if (o.sim) std::cout << "khepd: true errors: tools/eval/khep-eval score " << out << "\n";
  std::cout << std::flush;
  // Counted damage is said, not only filed in summary.json: a run can end
  // well over a line that is failing.
  if (const std::string damage = link.stats().DamageText(); !damage.empty())
    std::cerr << "khepd: link damage on " << port << ": " << damage << "\n";
  if (!failure.empty()) std::cerr << "khepd: run failed (exit 1): " << failure << "\n";
  return exit_code;
}

}  // namespace

int RunCommand(const RunOptions& o) {
  Config config;
  uint64_t duration_ms = 0;
  uint64_t wall_limit_ms = 0;
  std::string world_file;
  WorldInfo world;
  std::unique_ptr<Pipeline> pipeline_owner;
  std::unique_ptr<ResumePoint> resume;
  std::optional<view::ViewOptions> view_options;
  try {
    if (!o.duration.empty()) duration_ms = ParseDurationMs(o.duration);
    if (!o.wall_limit.empty()) wall_limit_ms = ParseDurationMs(o.wall_limit, "--wall-limit");
    std::string world_name = o.sim && !o.sim_world.empty() ? o.sim_world : o.world;
    if (o.sim && world_name.empty()) world_name = "iar2016";
    if (!world_name.empty()) {
      world_file = ResolveWorld(world_name);
      world = LoadWorldInfo(world_file);
    }
    if (!o.config.empty()) LoadConfigFile(o.config, &config);
    if (!o.ir_calibration.empty()) LoadIrCalibrationFile(o.ir_calibration, &config.ir_model);
    if (o.baud) {
      if (!io::IsSupportedBaud(*o.baud)) {
        throw ConfigError("--baud: " + std::to_string(*o.baud) +
                          " is not a Khepera II rate (9600, 19200, 38400, 57600, 115200)");
      }
      config.baud = *o.baud;
    }
    if (o.protocol) {
      std::optional<link::Protocol> p = link::ParseProtocol(*o.protocol);
      if (!p)
        throw ConfigError("--protocol: expected auto, binary or stock, got '" + *o.protocol + "'");
      config.protocol = *p;
    }
    ResolveDefaults(&config);
    if (!o.map.empty()) {
      config.map_path = AbsolutePath(o.map);
      config.map_stored.clear();
    } else if (!config.map_path.empty()) {
      config.map_path = AbsolutePath(config.map_path);
    }
    if (o.calibrate && !config.map_path.empty())
      throw ConfigError(
          "khepd calibrate: navigation.map: the calibration needs the world's own map (a map "
          "khepd built is measured with the model being calibrated)");
    // The map before the defaults that depend on the world having one.
    StoreMapFile(&config);
    UseMapFile(config, &world);
    ResolveNavigation(o, world, &config);
    if (!o.resume.empty()) {
      // The killed run's configuration and world, as a replay takes them.
      if (!o.sim_world.empty()) {
        throw ConfigError("--resume: the world is the log's: give --sim without a WORLD");
      }
      resume = std::make_unique<ResumePoint>();
      if (!LoadResumePoint(o.resume, resume.get())) return kExitUsage;
      config = Config();
      if (!ConfigFromLog(resume->reader, &config)) {
        throw ConfigError(o.resume + "/khepd.klog holds no configuration to resume with");
      }
      ResolveDefaults(&config);
      world = WorldFor(config);
      world_file = config.world_path;
      if (o.sim && world_file.empty()) throw ConfigError("--resume --sim: the log names no world");
      if (config.nav_mode == NavMode::kMapOnly) {
        throw ConfigError(
            "--resume: a map-only run maps from one simulator's truth: not resumable");
      }
    }
    if (!o.view.empty()) view_options = ResolveViewOptions(o.view, o.view_token, kRunViewActions);
    // Built before anything starts, so a mode the world cannot serve is a
    // usage error with nothing left behind.
    pipeline_owner = std::make_unique<Pipeline>(config, world);
  } catch (const ConfigError& e) {
    std::cerr << "khepd: " << e.what() << "\n";
    return kExitUsage;
  }
  Pipeline& pipeline = *pipeline_owner;

  std::string out = !o.resume.empty() ? o.resume : o.out.empty() ? DefaultOutDir() : o.out;
  std::string error;
  if (!MakeDirs(out, &error)) {
    std::cerr << "khepd: --out: " << error << "\n";
    return kExitUsage;
  }
  const std::string log_path = out + "/khepd.klog";
  if (!resume && FileExists(log_path)) {
    std::cerr << "khepd: --out: " << out
              << " already holds a khepd.klog (logs are never overwritten); choose another --out\n";
    return kExitUsage;
  }
  log::KlogWriter writer;
  if (resume ? !writer.Append(log_path, resume->whole_bytes, &error)
             : !writer.Create(log_path, &error)) {
    std::cerr << "khepd: " << error << "\n";
    return kExitFailure;
  }
  TrajectoryFiles traj;
  if (!traj.Open(out, &error)) {
    std::cerr << "khepd: " << error << "\n";
    return kExitFailure;
  }
  traj.Attach(&pipeline);
  if (resume) {
    // The killed run's state (map, estimate, mission, mission time, the
    // trajectories) is what its log replays to; the live run goes on from
    // there, as after a robot restart.
    ReplayLogInto(std::move(resume->reader), &pipeline);
    std::cout << "khepd: resuming " << log_path << " after its " << resume->records
              << " records: mission time " << Fixed3(pipeline.mission_t_ms() / 1000.0) << " s";
    if (const task::Mission* m = pipeline.mission()) {
      std::cout << ", " << m->counters().rounds << " rounds, " << m->counters().food_delivered
                << " food delivered";
    }
    std::cout << "\n" << std::flush;
  }
  InstallStopSignals();

  // The web view, before the simulator: a port in use leaves nothing running.
  std::unique_ptr<view::ViewServer> view_server;
  std::unique_ptr<ViewPublisher> view_publisher;
  if (view_options) {
    view_server = std::make_unique<view::ViewServer>(*view_options);
    if (!view_server->Start(&error)) {
      std::cerr << "khepd: " << error << "\n";
      return kExitFailure;
    }
    view_publisher = std::make_unique<ViewPublisher>(view_server.get());
    if (o.sim) {
      view_publisher->set_truth_file((resume ? resume->next_sim_dir : out + "/sim") +
                                     "/trajectory.tum");
    }
    std::cout << "khepd: view at " << view_server->url() << "\n" << std::flush;
  }

  // The simulator, when asked for, on its own pseudo-terminal.
  SimProcess sim;
  std::string port = o.port;
  if (o.sim) {
    port = out + "/sim.pty";
    if (const int rc = StartSimulator(o, config, world_file, out, port, &sim, resume.get());
        rc != kExitOk)
      return rc;
  }

  // Resumed: host time goes on from the killed run's last record.
  const uint64_t resume_us = resume ? resume->last_host_us + 1000u : 0;
  const uint64_t epoch_us = io::MonotonicUs() > resume_us ? io::MonotonicUs() - resume_us : 0;
  link::SerialLinkOptions lo;
  lo.port = port;
  lo.baud = config.baud;
  lo.protocol = config.protocol;
  lo.heartbeat_ms = config.heartbeat_ms;
  lo.ack_timeout_ms = config.ack_timeout_ms;
  lo.max_retries = config.max_retries;
  lo.silence_ms = config.silence_ms;
  lo.reopen_max_ms = config.reopen_max_ms;
  lo.telemetry_period_ms = static_cast<uint16_t>(config.telemetry_period_ms);
  // khep-sim --fast waits for the mission's answer to each TELEMETRY
  // (StartSimulator: wait_for_answers).
  lo.peer_waits_for_us =
      o.sim && o.fast &&
      (config.drive_mode == DriveMode::kMission || config.drive_mode == DriveMode::kCalibrate ||
       config.drive_mode == DriveMode::kExplore) &&
      config.protocol != link::Protocol::kStock;
  link::SerialLink link(lo, &writer, epoch_us);
  if (resume) {
    writer.OnRecord(link::MakeTextEvent(link::EventType::kNote,
                                        "resumed: the run killed after record " +
                                            std::to_string(resume->records) + " goes on here"));
  } else {
    writer.OnRecord(link::MakeTextEvent(link::EventType::kConfig, config.ToYaml()));
  }
  io::IoError open_error = link.Open();
  if (!open_error.ok()) {
    std::cerr << "khepd: " << open_error.message << "\n";
    return kExitFailure;
  }

  if (!writer.SyncEvery(log::kKlogSyncPeriodMs)) {
    std::cerr << "khepd: warning: cannot start the thread that syncs " << log_path
              << " to the disk every " << log::kKlogSyncPeriodMs
              << " ms: it is synced only at the end (a power cut may lose more)\n";
  }

  RunLoopOptions lopt;
  lopt.port = port;
  lopt.status_line = o.status == "line" || (o.status == "auto" && isatty(STDOUT_FILENO));
  lopt.status_plain = o.status == "plain" || (o.status == "auto" && !lopt.status_line);
  lopt.duration_ms = duration_ms;
  lopt.wall_limit_ms = wall_limit_ms;
  lopt.out_dir = out;
  lopt.output_failure = [&traj] { return traj.Failure(); };
  lopt.view = view_server.get();
  lopt.view_publisher = view_publisher.get();
  if (world.map_from_file) std::cout << "khepd: " << DescribeMapFile(world) << "\n";
  std::cout << "khepd: " << (o.sim ? "simulator" : "port") << " " << port << ", " << config.baud
            << " baud, protocol " << link::ProtocolName(config.protocol) << ", mode "
            << NavModeName(config.nav_mode) << " (start " << StartKindName(config.start)
            << "), task " << DriveModeName(config.drive_mode) << ", output in " << out << "\n"
            << std::flush;
  RunLoopResult loop;
  try {
    loop = RunEventLoop(lopt, config, &pipeline, &link, &writer, epoch_us, o.sim ? &sim : nullptr);
  } catch (...) {
    // The wheels first, then the log closed; main names what failed.
    std::cerr << "khepd: run stopped by an error: stopping the wheels on " << port << "\n";
    link.StopWheels(1000);
    writer.Close();
    throw;
  }
  if (view_server) view_server->Stop();
  // The simulator flushes its ground truth when it ends: stop it before
  // reading sim/.
  if (o.sim) sim.Stop(5000);
  RunLoopResult ended = loop;
  const std::string traj_failure = traj.Close();
  writer.Close();
  // Failed after the loop (the last buffered lines, the log's final sync):
  // the wheels are stopped already.
  for (const std::string& f : {traj_failure, writer.error()}) {
    if (f.empty() || !ended.failure.empty()) continue;
    std::cerr << "khepd: " << f << "\n";
    ended.failure = f;
    ended.exit_code = kExitFailure;
  }

  return WriteRunOutputs(o, config, world, pipeline, link, writer, traj, ended, out, port,
                         duration_ms);
}

// What a replay of a log runs on (khepd replay, log export --mcap): the
// configuration stored in the log with config_path's over it, its world,
// the pipeline, and the simulator's true track: for a map-only log always
// (it maps from it), for every log when every_mode. truth_path defaults to
// sim/trajectory.tum beside the log; a default that is missing is no
// error, a truth_path given that cannot be read is one for every_mode (a
// map-only replay says so and maps nothing). The pipeline points at
// truth: a ReplaySetup is filled in place and never moved.
struct ReplaySetup {
  Config config;
  WorldInfo world;
  TruthTrack truth;
  bool has_truth = false;
  std::unique_ptr<Pipeline> pipeline;
};

// kExitOk, or the exit code (the message printed).
int PrepareReplay(log::KlogReader& reader, const std::string& log_path,
                  const std::string& config_path, const std::string& truth_path, bool every_mode,
                  bool quiet, ReplaySetup* r) {
  try {
    if (!ConfigFromLog(reader, &r->config)) {
      std::cerr << "khepd: " << log_path << " holds no configuration; using the defaults\n";
    }
    if (!config_path.empty()) LoadConfigFile(config_path, &r->config);
    ResolveDefaults(&r->config);
    r->world = WorldFor(r->config);
    r->pipeline = std::make_unique<Pipeline>(r->config, r->world);
  } catch (const ConfigError& e) {
    std::cerr << "khepd: " << e.what() << "\n";
    return kExitUsage;
  }
  const bool map_only = r->config.nav_mode == NavMode::kMapOnly;
  if (!map_only && !every_mode) return kExitOk;
  const std::string path =
      truth_path.empty() ? DirName(log_path) + "/sim/trajectory.tum" : truth_path;
  std::string terr;
  if (!truth_path.empty() || FileExists(path) || map_only) {
    r->has_truth = r->truth.Load(path, &terr);
  }
  if (!r->has_truth && !truth_path.empty() && every_mode) {
    std::cerr << "khepd: --truth: " << terr << "\n";
    return kExitUsage;
  }
  if (map_only) {
    if (r->has_truth) {
      r->pipeline->set_truth(&r->truth);
    } else if (!quiet) {
      std::cerr << "khepd: map-only log without ground truth (" << terr << "): no map\n";
    }
  }
  return kExitOk;
}

int ReplayCommand(const ReplayOptions& o) {
  log::KlogReader reader;
  if (!OpenLog(o.log, &reader)) return kExitUsage;
  ReplaySetup setup;
  if (const int setup_code =
          PrepareReplay(reader, o.log, o.config, o.truth, false, o.quiet, &setup);
      setup_code != kExitOk) {
    return setup_code;
  }
  Pipeline* pipeline = setup.pipeline.get();
  TrajectoryFiles traj;
  std::string error;
  if (!o.out.empty()) {
    if (!MakeDirs(o.out, &error)) {
      std::cerr << "khepd: --out: " << error << "\n";
      return kExitUsage;
    }
    if (!traj.Open(o.out, &error)) {
      std::cerr << "khepd: " << error << "\n";
      return kExitFailure;
    }
    traj.Attach(pipeline);
  }
  const log::KlogDamage damage = reader.damage();
  ReplayLogInto(std::move(reader), pipeline);
  const std::string text = pipeline->Summary();
  int code = kExitOk;
  if (!o.out.empty()) {
    if (const std::string f = traj.Close(); !f.empty()) {
      std::cerr << "khepd: " << f << "\n";
      code = kExitFailure;
    }
    WriteText(o.out + "/pipeline.txt", text);
    std::string map_error;
    WriteMapFiles(o.out, *pipeline, &map_error);
    if (!map_error.empty()) std::cerr << "khepd: map not saved: " << map_error << "\n";
    if (const localisation::Localisability* layer = pipeline->localisability()) {
      std::string layer_error;
      if (!WriteLocalisabilityFiles(o.out, *layer, &layer_error)) {
        std::cerr << "khepd: localisability layer not saved: " << layer_error << "\n";
        code = kExitFailure;
      }
    }
    // Slam's mission: the map it froze, as the run wrote it at the switch.
    if (const MappingEnd* m = pipeline->mapping_end(); m && m->failure.empty()) {
      if (const std::string e = WriteSlamMap(o.out + "/slam_map.yaml", pipeline->slam_map());
          !e.empty()) {
        std::cerr << "khepd: " << e << "\n";
        code = kExitFailure;
      }
    }
    // The run's simulator folder beside the log, as a run draws it.
    const std::string sim_dir = DirName(o.log) + "/sim";
    const bool whole_truth = FileExists(sim_dir) && !FileExists(DirName(o.log) + "/sim.1");
    std::string pic_error;
    if (!WritePicture(o.out, *pipeline, *pipeline, whole_truth ? sim_dir : "", &pic_error)) {
      std::cerr << "khepd: mission picture not saved: " << pic_error << "\n";
      code = kExitFailure;
    }
  }
  if (!o.quiet) std::cout << text << std::flush;
  return ReportDamage(o.log, damage, o.allow_damage, code);
}

namespace {

std::string Megabytes(uint64_t bytes) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.1f MB", bytes / 1e6);
  return buf;
}

int McapExportCommand(const ExportOptions& o) {
  if (!o.output.empty()) {
    std::cerr << "khepd: log export: --mcap names its output file; -o/--output is for --csv and "
                 "--tum\n";
    return kExitUsage;
  }
  if (!(o.scene_hz > 0 && o.scene_hz <= 50)) {
    std::cerr << "khepd: log export: --scene-hz: expected 0 < HZ <= 50 (TELEMETRY comes at 50 Hz), "
                 "got "
              << o.scene_hz << "\n";
    return kExitUsage;
  }
  if (!(o.particles_hz > 0 && o.particles_hz <= o.scene_hz)) {
    std::cerr << "khepd: log export: --particles-hz: expected 0 < HZ <= --scene-hz (" << o.scene_hz
              << "), got " << o.particles_hz << "\n";
    return kExitUsage;
  }
  if (!(o.map_period_s >= 0 && o.map_period_s <= 3600)) {
    std::cerr << "khepd: log export: --map-period: expected 0..3600 s, got " << o.map_period_s
              << "\n";
    return kExitUsage;
  }
  log::KlogReader reader;
  if (!OpenLog(o.log, &reader)) return kExitUsage;
  ReplaySetup setup;
  const int code = PrepareReplay(reader, o.log, o.config, o.truth, true, o.quiet, &setup);
  if (code != kExitOk) return code;
  const log::KlogDamage damage = reader.damage();
  struct stat st;
  const uint64_t log_bytes = stat(o.log.c_str(), &st) == 0 ? static_cast<uint64_t>(st.st_size) : 0;
  // Progress on stderr for logs of a megabyte or more (about 90 s of a run),
  // every tenth of the log.
  const bool progress = !o.quiet && log_bytes >= 1000000;
  int next_tenth = 1;
  McapExportOptions eo;
  eo.scene_hz = o.scene_hz;
  eo.particles_hz = o.particles_hz;
  eo.map_period_s = o.map_period_s;
  eo.max_particles = o.particles;
  uint64_t messages = 0, bytes = 0, telemetry = 0;
  const io::IoError err = io::WriteFileAtomically(o.mcap, [&](std::FILE* f) {
    // The sink keeps the errno of a failed write: the replay that stops
    // after it may call what changes errno.
    int sink_errno = 0;
    log::McapWriter w([f, &sink_errno](const uint8_t* d, size_t n) {
      errno = 0;
      if (std::fwrite(d, 1, n, f) == n) return true;
      sink_errno = errno != 0 ? errno : EIO;
      return false;
    });
    McapExporter ex(&w, setup.pipeline.get(), setup.has_truth ? &setup.truth : nullptr, eo);
    bool ok = w.Open("", "khepd (khep, MCAP writer from the specification)") && ex.Begin();
    if (ok) {
      ReplayLogInto(std::move(reader), setup.pipeline.get(), nullptr, [&](uint64_t offset) {
        if (!ex.AfterEvent()) {
          ok = false;
          return false;
        }
        if (progress && offset * 10 >= log_bytes * next_tenth) {
          std::cerr << "khepd: log export: " << next_tenth * 10 << "% of " << o.log << " ("
                    << Fixed3(setup.pipeline->mission_t_ms() / 1000.0) << " s of mission time, "
                    << Megabytes(w.bytes()) << " written)\n";
          next_tenth = static_cast<int>(offset * 10 / log_bytes) + 1;
        }
        return true;
      });
    }
    ok = ok && ex.Finish() && w.Close();
    messages = w.messages();
    bytes = w.bytes();
    telemetry = ex.telemetry();
    if (!ok) errno = sink_errno;
    return ok;
  });
  if (!err.ok()) {
    std::cerr << "khepd: log export: " << err.message << " (" << o.mcap << " left as it was)\n";
    return ReportDamage(o.log, damage, o.allow_damage, kExitFailure);
  }
  if (!o.quiet) {
    std::cout << "khepd: log export: " << o.mcap << ": " << messages << " messages, "
              << Megabytes(bytes) << ", " << telemetry << " TELEMETRY, "
              << Fixed3(setup.pipeline->mission_t_ms() / 1000.0) << " s of mission time\n";
  }
  return ReportDamage(o.log, damage, o.allow_damage, kExitOk);
}

}  // namespace

int ViewCommand(const ViewCommandOptions& o) {
  log::KlogReader reader;
  if (!OpenLog(o.log, &reader)) return kExitUsage;
  Config config;
  WorldInfo world;
  view::ViewOptions vo;
  try {
    vo = ResolveViewOptions(o.view, o.view_token, kReplayViewActions);
    if (!(o.speed >= 0.05 && o.speed <= 200)) {
      throw ConfigError("--speed: " + std::to_string(o.speed) + " is not within 0.05 to 200");
    }
    if (!ConfigFromLog(reader, &config)) {
      std::cerr << "khepd: " << o.log << " holds no configuration; using the defaults\n";
    }
    if (!o.config.empty()) LoadConfigFile(o.config, &config);
    ResolveDefaults(&config);
    world = WorldFor(config);
    Pipeline check(config, world);
  } catch (const ConfigError& e) {
    std::cerr << "khepd: " << e.what() << "\n";
    return kExitUsage;
  }
  ReportDamage(o.log, reader.damage(), true, kExitOk);
  const log::LogSummary summary = log::Summarise(reader);
  // The true track, when the simulator left one beside the log.
  TruthTrack truth;
  const std::string truth_path = o.truth.empty() ? DirName(o.log) + "/sim/trajectory.tum" : o.truth;
  std::string terr;
  const bool have_truth = truth.Load(truth_path, &terr) && !truth.empty();
  if (!have_truth && !o.truth.empty()) {
    std::cerr << "khepd: --truth: " << terr << "\n";
    return kExitUsage;
  }
  ReplayViewSetup setup;
  setup.end_s = summary.telemetry_span_ms / 1000.0;
  setup.speed = o.speed;
  setup.start = [&](std::unique_ptr<Pipeline>* p, std::unique_ptr<LogReplayer>* r) {
    log::KlogReader fresh;
    if (!OpenLog(o.log, &fresh)) return false;
    *p = std::make_unique<Pipeline>(config, world);
    if (have_truth && config.nav_mode == NavMode::kMapOnly) (*p)->set_truth(&truth);
    *r = std::make_unique<LogReplayer>(std::move(fresh), p->get());
    return true;
  };
  InstallStopSignals();
  view::ViewServer server(vo);
  std::string error;
  if (!server.Start(&error)) {
    std::cerr << "khepd: " << error << "\n";
    return kExitFailure;
  }
  ViewPublisher publisher(&server);
  if (have_truth) publisher.set_truth_track(&truth);
  std::cout << "khepd: " << o.log << ": " << summary.telemetry << " telemetry frames, "
            << Fixed3(setup.end_s) << " s of robot time; view at " << server.url() << " (^C ends)\n"
            << std::flush;
  return RunReplayView(setup, &server, &publisher);
}

int LogInfoCommand(const std::string& path, bool allow_damage) {
  log::KlogReader reader;
  if (!OpenLog(path, &reader)) return kExitUsage;
  std::cout << log::FormatSummary(log::Summarise(reader)) << std::flush;
  return ReportDamage(path, reader.damage(), allow_damage, kExitOk);
}

int LogExportCommand(const ExportOptions& o) {
  if (int(o.csv) + int(o.tum) + int(!o.mcap.empty()) != 1) {
    std::cerr << "khepd: log export: give exactly one of --csv, --tum and --mcap OUT.mcap\n";
    return kExitUsage;
  }
  if (!o.mcap.empty()) return McapExportCommand(o);
  if (o.source != "firmware" && o.source != "host") {
    std::cerr << "khepd: log export: --source: expected firmware or host, got '" << o.source
              << "'\n";
    return kExitUsage;
  }
  log::KlogReader reader;
  if (!OpenLog(o.log, &reader)) return kExitUsage;
  const log::KlogDamage damage = reader.damage();
  std::ofstream file;
  std::ostream* out = &std::cout;
  if (!o.output.empty()) {
    file.open(o.output, std::ios::trunc);
    if (!file) {
      std::cerr << "khepd: cannot write " << o.output << "\n";
      return kExitFailure;
    }
    out = &file;
  }
  if (o.csv) {
    log::ExportTelemetryCsv(reader, *out);
  } else if (o.source == "firmware") {
    log::ExportFirmwareTum(reader, *out);
  } else {
    Config config;
    WorldInfo world;
    try {
      ConfigFromLog(reader, &config);
      ResolveDefaults(&config);
      // Only dead reckoning matters here: no localiser, no mission.
      config.nav_mode = NavMode::kDeadReckoning;
      config.start = StartKind::kKnown;
      config.drive_mode = DriveMode::kIdle;
      world = WorldFor(config);
    } catch (const ConfigError& e) {
      std::cerr << "khepd: " << e.what() << "\n";
      return kExitUsage;
    }
    Pipeline pipeline(config, world);
    pipeline.set_trajectory_outputs(out, nullptr);
    ReplayLogInto(std::move(reader), &pipeline);
  }
  out->flush();
  if (!*out) {
    std::cerr << "khepd: log export: cannot write " << (o.output.empty() ? "stdout" : o.output)
              << "\n";
    return ReportDamage(o.log, damage, o.allow_damage, kExitFailure);
  }
  return ReportDamage(o.log, damage, o.allow_damage, kExitOk);
}

}  // namespace khep::app
