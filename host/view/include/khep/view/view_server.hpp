// The web view's server: one page (compiled into the program, page/), a
// stream of frames as server-sent events, and a few controls. It knows
// nothing of robots: the caller offers frames as closures that render
// them (JSON text) and takes the controls the page sent.
//
// Threads. The caller's loop (khepd's 50 Hz loop) only calls Offer() and
// TakeControl(), which never block: both try the lock once and give up
// (the frame is skipped, the control waits for the next turn) when a view
// thread holds it. A worker thread renders the latest frame offered on
// each channel (a single slot per channel: a newer offer replaces an older
// one not yet rendered), so serialisation costs the loop nothing. Each
// client's stream writes the newest rendered frame when its socket can take
// it: a slow client misses frames, and nothing queues for it.
//
// Bounds and safety (ViewOptions): at most max_connections connections are
// served at a time (further ones wait in the kernel's listen queue), at
// most max_streams of them event streams (more: 503); a request larger
// than max_request_bytes gets 413; more than requests_per_s (burst
// request_burst) gets 429; only the fixed routes below exist (no path of a
// request reaches the file system); on a loopback address the Host header
// must name a loopback host (a web page elsewhere cannot reach the view by
// DNS rebinding). The token: controls always need it (header X-View-Token),
// and on a non-loopback address the event stream too (?token=); the page
// takes it from its own address (the URL url() returns). Nothing a request
// does throws out of a handler.
//
// Routes: GET / (the page), GET /view.js, GET /view.css, GET /events (the
// stream: "event: <channel>" then "data: <frame>", and a comment line as a
// keep-alive every second without frames, and "event: end" when the server
// stops, so the page closes the stream rather than reconnect), POST /control?action=A[&value=V]
// (204, or 400 for an action not in ViewOptions::actions, 403 without the
// token, 503 when the control queue is full).
#ifndef KHEP_HOST_VIEW_VIEW_SERVER_HPP_
#define KHEP_HOST_VIEW_VIEW_SERVER_HPP_

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace khep::view {

// The channels a stream carries; each keeps only its newest frame.
enum class Channel : int {
  kScene = 0,  // what changes every frame (poses, particles, state)
  kMap = 1,    // what changes seldom (the maps); sent again to each new client
};
inline constexpr int kChannelCount = 2;
const char* ChannelName(Channel c);

struct ViewOptions {
  std::string host = "127.0.0.1";  // the address to bind
  int port = 0;                    // 0: any free port (port() says which)
  // Controls' secret (and the stream's on a non-loopback host); empty: a
  // random one is made (128 bits from /dev/urandom).
  std::string token;
  std::vector<std::string> actions;  // the control actions accepted
  size_t max_connections = 8;
  size_t max_streams = 4;
  size_t max_request_bytes = 16 * 1024;  // body (413 above); headers are limited by httplib
  double requests_per_s = 20;            // over all clients
  double request_burst = 60;
  size_t max_controls_queued = 16;
  int write_timeout_ms = 3000;  // a client that takes nothing this long is dropped
  // Each connection's kernel send buffer (SO_SNDBUF; the kernel doubles it):
  // what a client that reads nothing holds before its writes block.
  size_t socket_send_bytes = 64 * 1024;
  int read_timeout_ms = 3000;  // a request that does not arrive this long is dropped
};

// A control the page sent, in arrival order.
struct ControlRequest {
  std::string action;  // one of ViewOptions::actions
  double value = 0;    // ?value= (0 without)
};

// Counters, for the run's report and the tests.
struct ViewCounters {
  uint64_t frames_offered = 0;   // Offer() calls that left a frame in a slot
  uint64_t frames_skipped = 0;   // Offer() calls that found the lock held
  uint64_t frames_rendered = 0;  // renders done by the worker
  uint64_t render_errors = 0;    // renders that threw (the frame is dropped)
  uint64_t frames_sent = 0;      // frames written to clients, all streams
  uint64_t requests = 0;
  uint64_t refused = 0;  // 4xx/5xx answers of the server's own checks
  uint64_t controls = 0;
};

// "[ADDR:]PORT" (PORT 0..65535; ADDR an IPv4 address or "localhost",
// default 127.0.0.1) into *host, *port. False with *error naming the
// option (`--view`) and what is wrong.
bool ParseViewAddress(const std::string& spec, std::string* host, int* port, std::string* error);
// True for 127.0.0.0/8, ::1 and "localhost".
bool IsLoopbackHost(const std::string& host);
// Standard base64 (RFC 4648, with padding).
std::string Base64(const uint8_t* data, size_t size);

class ViewServer {
 public:
  explicit ViewServer(ViewOptions o);
  ~ViewServer();
  ViewServer(const ViewServer&) = delete;
  ViewServer& operator=(const ViewServer&) = delete;

  // Binds and starts the threads. False with *error naming the address
  // (and errno text) when it cannot bind or listen.
  bool Start(std::string* error);
  // Stops accepting, ends the streams and joins the threads (idempotent).
  void Stop();

  int port() const { return port_; }
  const std::string& token() const { return options_.token; }
  // The page's address, with ?token= (give it to the user).
  std::string url() const;

  // Loop side, never blocks: leaves render in channel's slot (replacing a
  // frame not yet rendered), or drops it when the lock is busy. render
  // runs on the worker thread and must not touch the caller's live state:
  // give it copies. False when dropped or not started.
  bool Offer(Channel channel, std::function<std::string()> render);
  // Loop side, never blocks: the oldest control not yet taken, if any.
  std::optional<ControlRequest> TakeControl();
  // Event streams open now.
  size_t streams() const;
  ViewCounters counters() const;

 private:
  struct Shared;
  ViewOptions options_;
  int port_ = 0;
  std::shared_ptr<Shared> shared_;
};

}  // namespace khep::view

#endif  // KHEP_HOST_VIEW_VIEW_SERVER_HPP_
