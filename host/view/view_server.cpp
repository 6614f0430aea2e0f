#include "khep/view/view_server.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <httplib.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <mutex>
#include <random>
#include <thread>
#include <utility>

#include "page_files.hpp"

namespace khep::view {
namespace {

using Clock = std::chrono::steady_clock;

// httplib's own pool keeps an unbounded list of accepted connections; this
// one has a fixed number of workers and makes the accepting thread wait for
// a free one, so connections beyond it wait in the kernel's listen queue.
class BoundedPool : public httplib::TaskQueue {
 public:
  explicit BoundedPool(size_t n) {
    for (size_t i = 0; i < n; i++) threads_.emplace_back([this] { Work(); });
  }
  ~BoundedPool() override { shutdown(); }

  void enqueue(std::function<void()> fn) override {
    std::unique_lock<std::mutex> l(m_);
    free_cv_.wait(l, [&] { return busy_ + jobs_.size() < threads_.size() || shutdown_; });
    jobs_.push_back(std::move(fn));
    job_cv_.notify_one();
  }

  void shutdown() override {
    {
      std::lock_guard<std::mutex> l(m_);
      if (shutdown_) return;
      shutdown_ = true;
    }
    job_cv_.notify_all();
    free_cv_.notify_all();
    for (std::thread& t : threads_) t.join();
  }

 private:
  void Work() {
    for (;;) {
      std::function<void()> fn;
      {
        std::unique_lock<std::mutex> l(m_);
        job_cv_.wait(l, [&] { return shutdown_ || !jobs_.empty(); });
        if (jobs_.empty()) return;
        fn = std::move(jobs_.front());
        jobs_.pop_front();
        busy_++;
      }
      try {
        fn();
      } catch (...) {
        // A connection's failure ends that connection only.
      }
      {
        std::lock_guard<std::mutex> l(m_);
        busy_--;
      }
      free_cv_.notify_one();
    }
  }

  std::mutex m_;
  std::condition_variable job_cv_;
  std::condition_variable free_cv_;
  std::deque<std::function<void()>> jobs_;
  std::vector<std::thread> threads_;
  size_t busy_ = 0;
  bool shutdown_ = false;
};

std::string RandomToken() {
  unsigned char b[16] = {};
  bool ok = false;
  const int fd = ::open("/dev/urandom", O_RDONLY | O_CLOEXEC);
  if (fd >= 0) {
    ok = ::read(fd, b, sizeof(b)) == static_cast<ssize_t>(sizeof(b));
    ::close(fd);
  }
  if (!ok) {
    std::random_device rd;
    for (unsigned char& c : b) c = static_cast<unsigned char>(rd());
  }
  static const char kHex[] = "0123456789abcdef";
  std::string t;
  for (unsigned char c : b) {
    t += kHex[c >> 4];
    t += kHex[c & 15];
  }
  return t;
}

// Compares in time independent of where the strings differ.
bool SameSecret(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  unsigned char d = 0;
  for (size_t i = 0; i < a.size(); i++) d |= static_cast<unsigned char>(a[i] ^ b[i]);
  return d == 0;
}

// The host part of a Host header ("127.0.0.1:8080", "[::1]:80", "localhost").
std::string HostPart(const std::string& h) {
  if (!h.empty() && h[0] == '[') {
    const size_t e = h.find(']');
    return e == std::string::npos ? h : h.substr(1, e - 1);
  }
  const size_t c = h.rfind(':');
  return c == std::string::npos ? h : h.substr(0, c);
}

const EmbeddedFile* PageFile(const char* name) {
  for (size_t i = 0; i < kEmbeddedFileCount; i++) {
    if (std::strcmp(kEmbeddedFiles[i].name, name) == 0) return &kEmbeddedFiles[i];
  }
  return nullptr;
}

}  // namespace

// The last event of every stream when the server stops.
constexpr char kEndEvent[] = "event: end\ndata: {}\n\n";

const char* ChannelName(Channel c) { return c == Channel::kMap ? "map" : "scene"; }

bool IsLoopbackHost(const std::string& host) {
  if (host == "localhost" || host == "::1") return true;
  in_addr a{};
  if (inet_pton(AF_INET, host.c_str(), &a) != 1) return false;
  return (ntohl(a.s_addr) >> 24) == 127;
}

bool ParseViewAddress(const std::string& spec, std::string* host, int* port, std::string* error) {
  std::string h = "127.0.0.1";
  std::string p = spec;
  const size_t colon = spec.rfind(':');
  if (colon != std::string::npos) {
    h = spec.substr(0, colon);
    p = spec.substr(colon + 1);
    in_addr a{};
    if (h != "localhost" && inet_pton(AF_INET, h.c_str(), &a) != 1) {
      *error = "--view: '" + h + "' is not an IPv4 address (give ADDR:PORT, e.g. 127.0.0.1:8080)";
      return false;
    }
  }
  char* end = nullptr;
  errno = 0;
  const long v = p.empty() ? -1 : std::strtol(p.c_str(), &end, 10);
  if (p.empty() || errno != 0 || *end != '\0' || v < 0 || v > 65535) {
    *error = "--view: port '" + p + "' is not a number 0..65535 (0: any free port)";
    return false;
  }
  *host = h == "localhost" ? "127.0.0.1" : h;
  *port = static_cast<int>(v);
  return true;
}

std::string Base64(const uint8_t* data, size_t size) {
  static const char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((size + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < size; i += 3) {
    const uint32_t v = (uint32_t{data[i]} << 16) | (uint32_t{data[i + 1]} << 8) | data[i + 2];
    out += kAlphabet[v >> 18];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += kAlphabet[v & 63];
  }
  if (i < size) {
    uint32_t v = uint32_t{data[i]} << 16;
    if (i + 1 < size) v |= uint32_t{data[i + 1]} << 8;
    out += kAlphabet[v >> 18];
    out += kAlphabet[(v >> 12) & 63];
    out += i + 1 < size ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

struct ViewServer::Shared {
  ViewOptions o;
  bool loopback = true;
  httplib::Server http;
  std::thread listener;
  std::thread worker;
  std::atomic<bool> stopping{false};
  bool started = false;

  // Offered, not yet rendered: one slot per channel.
  std::mutex offer_m;
  std::condition_variable offer_cv;
  std::function<std::string()> pending[kChannelCount];

  // Rendered: the newest frame per channel and how many there have been.
  std::mutex frame_m;
  std::condition_variable frame_cv;
  std::shared_ptr<const std::string> frame[kChannelCount];
  uint64_t seq[kChannelCount] = {};

  std::mutex control_m;
  std::deque<ControlRequest> controls;

  std::mutex rate_m;
  double rate_tokens = 0;
  Clock::time_point rate_last = Clock::now();

  std::atomic<size_t> streams{0};
  std::atomic<uint64_t> frames_offered{0}, frames_skipped{0}, frames_rendered{0}, render_errors{0},
      frames_sent{0}, requests{0}, refused{0}, controls_taken{0};

  bool TakeRateToken() {
    std::lock_guard<std::mutex> l(rate_m);
    const Clock::time_point now = Clock::now();
    const double dt_s = std::chrono::duration<double>(now - rate_last).count();
    rate_last = now;
    rate_tokens = std::min(o.request_burst, rate_tokens + dt_s * o.requests_per_s);
    if (rate_tokens < 1) return false;
    rate_tokens -= 1;
    return true;
  }

  void Refuse(httplib::Response& res, int status, const std::string& why) {
    refused++;
    res.status = status;
    res.set_content(why + "\n", "text/plain; charset=utf-8");
  }

  bool HasToken(const httplib::Request& req, bool header_only) {
    if (req.has_header("X-View-Token") && SameSecret(req.get_header_value("X-View-Token"), o.token))
      return true;
    return !header_only && req.has_param("token") &&
           SameSecret(req.get_param_value("token"), o.token);
  }

  void Render() {
    for (;;) {
      std::function<std::string()> todo[kChannelCount];
      {
        std::unique_lock<std::mutex> l(offer_m);
        offer_cv.wait(l, [&] {
          if (stopping) return true;
          for (auto& p : pending)
            if (p) return true;
          return false;
        });
        if (stopping) return;
        for (int c = 0; c < kChannelCount; c++) todo[c] = std::move(pending[c]), pending[c] = {};
      }
      for (int c = 0; c < kChannelCount; c++) {
        if (!todo[c]) continue;
        try {
          auto text = std::make_shared<const std::string>(std::string("event: ") +
                                                          ChannelName(static_cast<Channel>(c)) +
                                                          "\ndata: " + todo[c]() + "\n\n");
          {
            std::lock_guard<std::mutex> l(frame_m);
            frame[c] = std::move(text);
            seq[c]++;
          }
          frames_rendered++;
          frame_cv.notify_all();
        } catch (...) {
          render_errors++;
        }
      }
    }
  }

  void Routes() {
    http.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
      requests++;
      if (!TakeRateToken()) {
        Refuse(res, 429,
               "too many requests: at most " + std::to_string(o.requests_per_s) + " per second");
        return httplib::Server::HandlerResponse::Handled;
      }
      if (loopback && !IsLoopbackHost(HostPart(req.get_header_value("Host")))) {
        Refuse(res, 403, "this view answers only to a loopback Host (127.0.0.1 or localhost)");
        return httplib::Server::HandlerResponse::Handled;
      }
      return httplib::Server::HandlerResponse::Unhandled;
    });
    auto page = [this](const char* name, const char* type) {
      return [this, name, type](const httplib::Request&, httplib::Response& res) {
        const EmbeddedFile* f = PageFile(name);
        if (!f) return Refuse(res, 404, "not found");
        res.set_header("Cache-Control", "no-store");
        res.set_header("X-Content-Type-Options", "nosniff");
        res.set_header("Referrer-Policy", "no-referrer");
        res.set_header("Content-Security-Policy",
                       "default-src 'none'; script-src 'self'; style-src 'self'; "
                       "connect-src 'self'; img-src 'self'; frame-ancestors 'none'");
        res.set_content(reinterpret_cast<const char*>(f->data), f->size, type);
      };
    };
    http.Get("/", page("index.html", "text/html; charset=utf-8"));
    http.Get("/view.js", page("view.js", "text/javascript; charset=utf-8"));
    http.Get("/view.css", page("view.css", "text/css; charset=utf-8"));
    // The browser asks for an icon; an empty answer keeps its console quiet.
    http.Get("/favicon.ico",
             [](const httplib::Request&, httplib::Response& res) { res.status = 204; });
    http.Get("/events", [this](const httplib::Request& req, httplib::Response& res) {
      if (!loopback && !HasToken(req, false)) {
        return Refuse(res, 403, "the event stream needs ?token= on a non-loopback address");
      }
      if (streams.fetch_add(1) >= o.max_streams) {
        streams--;
        return Refuse(res, 503, "too many viewers: at most " + std::to_string(o.max_streams));
      }
      auto last = std::make_shared<std::array<uint64_t, kChannelCount>>();
      last->fill(0);
      res.set_header("Cache-Control", "no-store");
      res.set_chunked_content_provider(
          "text/event-stream",
          [this, last](size_t, httplib::DataSink& sink) {
            std::shared_ptr<const std::string> out[kChannelCount];
            bool any = false;
            {
              std::unique_lock<std::mutex> l(frame_m);
              frame_cv.wait_for(l, std::chrono::seconds(1), [&] {
                if (stopping) return true;
                for (int c = 0; c < kChannelCount; c++)
                  if (seq[c] != (*last)[c]) return true;
                return false;
              });
              if (stopping) {
                // A clean end, so the page closes its stream instead of
                // reconnecting to a server that has gone.
                const bool ok = sink.write(kEndEvent, sizeof(kEndEvent) - 1);
                sink.done();
                return ok;
              }
              // The map first: a scene is drawn over it.
              for (int c = kChannelCount - 1; c >= 0; c--) {
                if (seq[c] == (*last)[c]) continue;
                (*last)[c] = seq[c];
                out[c] = frame[c];
                any = true;
              }
            }
            if (!any) return sink.write(": keep-alive\n\n", 15);
            for (int c = kChannelCount - 1; c >= 0; c--) {
              if (!out[c]) continue;
              if (!sink.write(out[c]->data(), out[c]->size())) return false;
              frames_sent++;
            }
            return true;
          },
          [this](bool) { streams--; });
    });
    http.Post("/control", [this](const httplib::Request& req, httplib::Response& res) {
      if (!HasToken(req, true)) {
        return Refuse(res, 403, "controls need the view's token in the X-View-Token header");
      }
      ControlRequest c;
      c.action = req.get_param_value("action");
      bool known = false;
      for (const std::string& a : o.actions) known = known || a == c.action;
      if (!known) {
        std::string list;
        for (const std::string& a : o.actions) list += (list.empty() ? "" : ", ") + a;
        return Refuse(res, 400,
                      "action '" + c.action.substr(0, 40) + "' unknown (expected " + list + ")");
      }
      if (req.has_param("value")) {
        const std::string v = req.get_param_value("value");
        char* end = nullptr;
        c.value = std::strtod(v.c_str(), &end);
        if (v.empty() || *end != '\0' || !std::isfinite(c.value)) {
          return Refuse(res, 400, "value '" + v.substr(0, 40) + "' is not a number");
        }
      }
      {
        std::lock_guard<std::mutex> l(control_m);
        if (controls.size() >= o.max_controls_queued) {
          return Refuse(res, 503, "controls queue full, try again");
        }
        controls.push_back(std::move(c));
      }
      res.status = 204;
    });
    http.set_error_handler([](const httplib::Request&, httplib::Response& res) {
      if (res.body.empty()) {
        res.set_content("HTTP status " + std::to_string(res.status) + "\n",
                        "text/plain; charset=utf-8");
      }
    });
    http.set_exception_handler([this](const httplib::Request&, httplib::Response& res,
                                      std::exception_ptr) { Refuse(res, 500, "internal error"); });
  }
};

ViewServer::ViewServer(ViewOptions o) : options_(std::move(o)) {
  if (options_.token.empty()) options_.token = RandomToken();
}

ViewServer::~ViewServer() { Stop(); }

bool ViewServer::Start(std::string* error) {
  if (shared_) return shared_->started;
  auto s = std::make_shared<Shared>();
  s->o = options_;
  s->loopback = IsLoopbackHost(options_.host);
  s->rate_tokens = options_.request_burst;
  const size_t workers = std::max<size_t>(options_.max_connections, 2);
  s->http.new_task_queue = [workers] { return new BoundedPool(workers); };
  s->http.set_payload_max_length(options_.max_request_bytes);
  s->http.set_read_timeout(options_.read_timeout_ms / 1000,
                           (options_.read_timeout_ms % 1000) * 1000);
  s->http.set_write_timeout(options_.write_timeout_ms / 1000,
                            (options_.write_timeout_ms % 1000) * 1000);
  s->http.set_keep_alive_timeout(2);
  // httplib's default adds SO_REUSEPORT, with which a second khepd on the
  // same port would bind too and take half the connections: only
  // SO_REUSEADDR (a restart right after a stop binds at once).
  // The send buffer is fixed (accepted sockets inherit it): autotuned, a
  // client that reads nothing would take megabytes of frames before its
  // write blocks and the write timeout can drop it.
  const int sndbuf = static_cast<int>(options_.socket_send_bytes);
  s->http.set_socket_options([sndbuf](int sock) {
    int yes = 1;
    setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
    if (sndbuf > 0) setsockopt(sock, SOL_SOCKET, SO_SNDBUF, &sndbuf, sizeof(sndbuf));
  });
  s->Routes();
  errno = 0;
  const int port = options_.port == 0
                       ? s->http.bind_to_any_port(options_.host)
                       : (s->http.bind_to_port(options_.host, options_.port) ? options_.port : -1);
  if (port <= 0) {
    *error = "--view: cannot listen on " + options_.host + ":" + std::to_string(options_.port) +
             (errno ? std::string(" (") + std::strerror(errno) + ")" : std::string());
    return false;
  }
  port_ = port;
  Shared* raw = s.get();
  s->worker = std::thread([raw] { raw->Render(); });
  s->listener = std::thread([raw] { raw->http.listen_after_bind(); });
  // httplib's stop() does nothing before its loop runs: a Stop() right
  // after Start() would leave the listener in accept() for good.
  for (int i = 0; i < 2000 && !s->http.is_running(); i++) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  s->started = true;
  shared_ = std::move(s);
  return true;
}

void ViewServer::Stop() {
  if (!shared_ || !shared_->started) return;
  shared_->started = false;
  {
    std::lock_guard<std::mutex> a(shared_->offer_m);
    std::lock_guard<std::mutex> b(shared_->frame_m);
    shared_->stopping = true;
  }
  shared_->offer_cv.notify_all();
  shared_->frame_cv.notify_all();
  // The streams write their end event before the server stops (a client
  // that reads nothing is not waited for beyond this).
  for (int i = 0; i < 60 && shared_->streams > 0; i++) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  shared_->http.stop();
  if (shared_->listener.joinable()) shared_->listener.join();
  if (shared_->worker.joinable()) shared_->worker.join();
}

std::string ViewServer::url() const {
  const std::string host = options_.host == "0.0.0.0" ? "127.0.0.1" : options_.host;
  return "http://" + host + ":" + std::to_string(port_) + "/?token=" + options_.token;
}

bool ViewServer::Offer(Channel channel, std::function<std::string()> render) {
  if (!shared_ || !shared_->started) return false;
  std::unique_lock<std::mutex> l(shared_->offer_m, std::try_to_lock);
  if (!l.owns_lock()) {
    shared_->frames_skipped++;
    return false;
  }
  // The frame it replaces is freed after the lock is given back.
  std::function<std::string()> old = std::move(shared_->pending[static_cast<int>(channel)]);
  shared_->pending[static_cast<int>(channel)] = std::move(render);
  l.unlock();
  shared_->offer_cv.notify_one();
  shared_->frames_offered++;
  return true;
}

std::optional<ControlRequest> ViewServer::TakeControl() {
  if (!shared_ || !shared_->started) return std::nullopt;
  std::unique_lock<std::mutex> l(shared_->control_m, std::try_to_lock);
  if (!l.owns_lock() || shared_->controls.empty()) return std::nullopt;
  ControlRequest c = std::move(shared_->controls.front());
  shared_->controls.pop_front();
  shared_->controls_taken++;
  return c;
}

size_t ViewServer::streams() const { return shared_ ? shared_->streams.load() : 0; }

ViewCounters ViewServer::counters() const {
  ViewCounters c;
  if (!shared_) return c;
  c.frames_offered = shared_->frames_offered;
  c.frames_skipped = shared_->frames_skipped;
  c.frames_rendered = shared_->frames_rendered;
  c.render_errors = shared_->render_errors;
  c.frames_sent = shared_->frames_sent;
  c.requests = shared_->requests;
  c.refused = shared_->refused;
  c.controls = shared_->controls_taken;
  return c;
}

}  // namespace khep::view
