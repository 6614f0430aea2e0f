#include "khep/app/live_view.hpp"

#include <sys/resource.h>
#include <sys/stat.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <utility>

#include "khep/app/khepd_config.hpp"
#include "khep/app/scene.hpp"
#include "khep/io/serial_port.hpp"

namespace khep::app {

const std::vector<std::string> kRunViewActions = {"food", "pause", "resume", "stop"};
const std::vector<std::string> kReplayViewActions = {"play", "pause", "seek", "speed"};

view::ViewOptions ResolveViewOptions(const std::string& address, const std::string& token,
                                     const std::vector<std::string>& actions) {
  view::ViewOptions o;
  std::string error;
  if (!view::ParseViewAddress(address, &o.host, &o.port, &error)) throw ConfigError(error);
  if (!token.empty()) {
    if (token.size() < 8) throw ConfigError("--view-token: at least 8 characters");
    for (char c : token) {
      const bool ok = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
                      c == '-' || c == '_' || c == '.' || c == '~';
      if (!ok) {
        throw ConfigError(
            "--view-token: only A-Z a-z 0-9 - _ . ~ (it travels in the page's address)");
      }
    }
  } else if (!view::IsLoopbackHost(o.host)) {
    throw ConfigError("--view " + address + ": " + o.host +
                      " is not a loopback address: anyone who reaches it would see the robot; "
                      "give --view-token SECRET too (or bind 127.0.0.1)");
  }
  o.token = token;
  o.actions = actions;
  return o;
}

// Render-side state: only the server's worker thread touches it.
struct ViewPublisher::Worker {
  // khepd's CPU over the last half second or more.
  double cpu_percent = 0;
  double last_cpu_s = -1;
  uint64_t last_cpu_us = 0;
  // The ground truth file's last pose.
  off_t truth_size = -1;
  std::optional<ViewExtras::Truth> truth;

  void UpdateCpu() {
    const uint64_t now_us = io::MonotonicUs();
    if (last_cpu_s >= 0 && now_us - last_cpu_us < 500000) return;
    struct rusage ru;
    if (getrusage(RUSAGE_SELF, &ru) != 0) return;
    const double cpu_s = ru.ru_utime.tv_sec + ru.ru_utime.tv_usec * 1e-6 + ru.ru_stime.tv_sec +
                         ru.ru_stime.tv_usec * 1e-6;
    if (last_cpu_s >= 0)
      cpu_percent = 100.0 * (cpu_s - last_cpu_s) / ((now_us - last_cpu_us) * 1e-6);
    last_cpu_s = cpu_s;
    last_cpu_us = now_us;
  }

  // The last whole line of a TUM file that grows: "t x y z qx qy qz qw".
  void UpdateTruth(const std::string& path) {
    struct stat st;
    if (path.empty() || ::stat(path.c_str(), &st) != 0 || st.st_size == truth_size) return;
    truth_size = st.st_size;
    std::ifstream f(path, std::ios::binary);
    const off_t from = st.st_size > 4096 ? st.st_size - 4096 : 0;
    f.seekg(from);
    std::string tail(static_cast<size_t>(st.st_size - from), '\0');
    f.read(&tail[0], static_cast<std::streamsize>(tail.size()));
    tail.resize(static_cast<size_t>(f.gcount()));
    const size_t end = tail.rfind('\n');
    if (end == std::string::npos) return;
    const size_t begin = tail.rfind('\n', end == 0 ? 0 : end - 1);
    std::istringstream line(tail.substr(begin == std::string::npos ? 0 : begin + 1, end));
    double t, x, y, z, qx, qy, qz, qw;
    if (line.peek() == '#' || !(line >> t >> x >> y >> z >> qx >> qy >> qz >> qw)) return;
    ViewExtras::Truth tr;
    tr.pose = {x, y, 2 * std::atan2(qz, qw)};
    tr.t_s = t;
    truth = tr;
  }
};

ViewPublisher::ViewPublisher(view::ViewServer* server, double rate_hz)
    : server_(server),
      period_us_(static_cast<uint64_t>(1e6 / (rate_hz > 0 ? rate_hz : 20))),
      worker_(std::make_shared<Worker>()) {}

bool ViewPublisher::Due() const { return io::MonotonicUs() - last_scene_us_ >= period_us_; }

void ViewPublisher::Reset() {
  map_sent_ = false;
  map_version_ = 0;
}

void ViewPublisher::Offer(const Pipeline& p, ViewExtras x, bool force) {
  const uint64_t now_us = io::MonotonicUs();
  if (!force && now_us - last_scene_us_ < period_us_) return;
  last_scene_us_ = now_us;
  // The known map never changes: one copy, shared by every map frame.
  if (!known_taken_) {
    known_taken_ = true;
    if (const mapping::MapImage* k = KnownMap(p)) known_ = std::make_shared<mapping::MapImage>(*k);
  }
  const uint64_t version = BuiltMapVersion(p);
  if (!map_sent_ || (version != map_version_ && (force || now_us - last_map_us_ >= 1000000))) {
    auto built = std::make_shared<mapping::MapImage>(BuiltMapImage(p));
    std::shared_ptr<const mapping::MapImage> known = known_;
    if (server_->Offer(view::Channel::kMap, [known, built, version] {
          return MapJson(known.get(), built->width > 0 ? built.get() : nullptr, version);
        })) {
      map_sent_ = true;
      map_version_ = version;
      last_map_us_ = now_us;
    }
  }
  Scene scene = MakeScene(p);
  if (truth_track_) {
    TruePose tp;
    if (truth_track_->At(scene.t_ms / 1000.0, &tp)) {
      ViewExtras::Truth t;
      t.pose = {tp.x_m, tp.y_m, tp.theta_rad};
      t.t_s = tp.t_s;
      x.truth = t;
    }
  }
  std::shared_ptr<Worker> w = worker_;
  const std::string truth_file = truth_file_;
  const bool live = !x.replay;
  server_->Offer(view::Channel::kScene,
                 [w, truth_file, live, scene = std::move(scene), x = std::move(x)]() mutable {
                   w->UpdateCpu();
                   if (live) x.cpu_percent = w->cpu_percent;
                   if (!truth_file.empty()) {
                     w->UpdateTruth(truth_file);
                     x.truth = w->truth;
                   }
                   return SceneJson(scene, x);
                 });
}

}  // namespace khep::app
