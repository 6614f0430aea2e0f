// The view server over real loopback sockets: address parsing, base64, the
// newest frame per channel on the event stream, a render that throws, the
// controls' token and queue bound, 413 for a large body, and the loop side
// (Offer, TakeControl) before the server starts.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <stdexcept>
#include <string>
#include <thread>

#include "khep/view/view_server.hpp"

#include "cmocka_cpp.hpp"

namespace {

using khep::view::Base64;
using khep::view::Channel;
using khep::view::IsLoopbackHost;
using khep::view::ParseViewAddress;
using khep::view::ViewOptions;
using khep::view::ViewServer;

// One HTTP exchange on a new connection; reads until the server closes or
// until `until` appears (for the endless event stream). Returns all bytes.
std::string Exchange(int port, const std::string& request, const std::string& until = "") {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  timeval tv{5, 0};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
  if (connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) != 0) {
    close(fd);
    return "";
  }
  size_t sent = 0;
  while (sent < request.size()) {
    const ssize_t n = send(fd, request.data() + sent, request.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) break;
    sent += static_cast<size_t>(n);
  }
  std::string reply;
  char buf[4096];
  for (;;) {
    if (!until.empty() && reply.find(until) != std::string::npos) break;
    const ssize_t n = recv(fd, buf, sizeof(buf), 0);
    if (n <= 0) break;
    reply.append(buf, static_cast<size_t>(n));
  }
  close(fd);
  return reply;
}

std::string Post(int port, const std::string& path, const std::string& token,
                 const std::string& body = "") {
  std::string r = "POST " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n";
  if (!token.empty()) r += "X-View-Token: " + token + "\r\n";
  r += "Content-Length: " + std::to_string(body.size()) + "\r\n\r\n" + body;
  return Exchange(port, r);
}

int Status(const std::string& reply) {
  return reply.size() > 12 ? std::atoi(reply.substr(9, 3).c_str()) : 0;
}

ViewOptions Options() {
  ViewOptions o;
  o.token = "test-token-1234";
  o.actions = {"food", "stop"};
  o.max_controls_queued = 3;
  o.requests_per_s = 1000;
  o.request_burst = 1000;
  return o;
}

void test_addresses_parse_and_refuse(void** state) {
  (void)state;
  std::string host, error;
  int port = -1;
  assert_true(ParseViewAddress("8080", &host, &port, &error));
  assert_string_equal(host.c_str(), "127.0.0.1");
  assert_int_equal(port, 8080);
  assert_true(ParseViewAddress("0.0.0.0:0", &host, &port, &error));
  assert_string_equal(host.c_str(), "0.0.0.0");
  assert_int_equal(port, 0);
  assert_true(ParseViewAddress("localhost:81", &host, &port, &error));
  assert_string_equal(host.c_str(), "127.0.0.1");
  for (const char* bad : {"", "65536", "-1", "80x", "robot:80", "1.2.3:80", ":"}) {
    error.clear();
    assert_false(ParseViewAddress(bad, &host, &port, &error));
    assert_true(error.find("--view") != std::string::npos);
  }
  assert_true(IsLoopbackHost("127.0.0.1"));
  assert_true(IsLoopbackHost("127.4.5.6"));
  assert_true(IsLoopbackHost("localhost"));
  assert_true(IsLoopbackHost("::1"));
  assert_false(IsLoopbackHost("0.0.0.0"));
  assert_false(IsLoopbackHost("192.168.1.2"));
  assert_false(IsLoopbackHost("127.0.0.1.evil.example"));
}

void test_base64_matches_rfc4648(void** state) {
  (void)state;
  auto b64 = [](const char* s) {
    return Base64(reinterpret_cast<const uint8_t*>(s), std::strlen(s));
  };
  assert_string_equal(b64("").c_str(), "");
  assert_string_equal(b64("f").c_str(), "Zg==");
  assert_string_equal(b64("fo").c_str(), "Zm8=");
  assert_string_equal(b64("foo").c_str(), "Zm9v");
  assert_string_equal(b64("foob").c_str(), "Zm9vYg==");
  assert_string_equal(b64("fooba").c_str(), "Zm9vYmE=");
  assert_string_equal(b64("foobar").c_str(), "Zm9vYmFy");
  const uint8_t high[] = {0xff, 0xfe, 0x00};
  assert_string_equal(Base64(high, 3).c_str(), "//4A");
}

void test_loop_side_before_start_does_nothing(void** state) {
  (void)state;
  ViewServer s(Options());
  assert_false(s.Offer(Channel::kScene, [] { return std::string("{}"); }));
  assert_false(s.TakeControl().has_value());
  assert_int_equal(s.port(), 0);
  assert_int_equal(s.token().size(), 15);
  // No token given: a random one of 32 hex digits.
  ViewOptions o = Options();
  o.token.clear();
  ViewServer r(o);
  assert_int_equal(r.token().size(), 32);
}

void test_stream_sends_the_newest_frame_of_each_channel(void** state) {
  (void)state;
  ViewServer s(Options());
  std::string error;
  assert_true(s.Start(&error));
  assert_true(s.port() > 0);
  assert_true(s.Offer(Channel::kMap, [] { return std::string("{\"m\": 1}"); }));
  // A render that throws loses its frame only.
  assert_true(s.Offer(Channel::kScene, []() -> std::string { throw std::runtime_error("x"); }));
  for (int i = 0; i < 200 && s.counters().render_errors == 0; i++) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  assert_int_equal(s.counters().render_errors, 1);
  assert_true(s.Offer(Channel::kScene, [] { return std::string("{\"s\": 2}"); }));
  for (int i = 0; i < 200 && s.counters().frames_rendered < 2; i++) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  const std::string reply =
      Exchange(s.port(), "GET /events HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n", "{\"s\": 2}");
  assert_int_equal(Status(reply), 200);
  assert_true(reply.find("text/event-stream") != std::string::npos);
  const size_t map = reply.find("event: map\ndata: {\"m\": 1}\n\n");
  const size_t scene = reply.find("event: scene\ndata: {\"s\": 2}\n\n");
  assert_true(map != std::string::npos);
  assert_true(scene != std::string::npos);
  assert_true(map < scene);  // the map first, a scene is drawn over it
  s.Stop();
  assert_false(s.Offer(Channel::kScene, [] { return std::string("{}"); }));
}

void test_controls_need_the_token_and_are_bounded(void** state) {
  (void)state;
  ViewServer s(Options());
  std::string error;
  assert_true(s.Start(&error));
  const int port = s.port();
  assert_int_equal(Status(Post(port, "/control?action=food", "")), 403);
  assert_int_equal(Status(Post(port, "/control?action=food", "wrong-token-123")), 403);
  assert_int_equal(Status(Post(port, "/control?action=food&token=test-token-1234", "")), 403);
  assert_int_equal(Status(Post(port, "/control?action=dance", "test-token-1234")), 400);
  assert_int_equal(Status(Post(port, "/control?action=food&value=nan", "test-token-1234")), 400);
  assert_int_equal(
      Status(Post(port, "/control?action=food", "test-token-1234", std::string(20000, 'x'))), 413);
  assert_false(s.TakeControl().has_value());
  // The queue holds 3; the 4th waits for the loop (503), none is lost silently.
  assert_int_equal(Status(Post(port, "/control?action=food", "test-token-1234")), 204);
  assert_int_equal(Status(Post(port, "/control?action=stop&value=2.5", "test-token-1234")), 204);
  assert_int_equal(Status(Post(port, "/control?action=food", "test-token-1234")), 204);
  assert_int_equal(Status(Post(port, "/control?action=food", "test-token-1234")), 503);
  std::optional<khep::view::ControlRequest> c = s.TakeControl();
  assert_true(c.has_value());
  assert_string_equal(c->action.c_str(), "food");
  c = s.TakeControl();
  assert_string_equal(c->action.c_str(), "stop");
  assert_true(c->value == 2.5);
  assert_true(s.TakeControl().has_value());
  assert_false(s.TakeControl().has_value());
  // Fixed routes only; a foreign Host is refused on a loopback address.
  assert_int_equal(Status(Exchange(port,
                                   "GET /../etc/passwd HTTP/1.1\r\nHost: 127.0.0.1\r\n"
                                   "Connection: close\r\n\r\n")),
                   404);
  assert_int_equal(Status(Exchange(port,
                                   "GET / HTTP/1.1\r\nHost: evil.example\r\n"
                                   "Connection: close\r\n\r\n")),
                   403);
  const std::string page =
      Exchange(port, "GET / HTTP/1.1\r\nHost: localhost\r\nConnection: close\r\n\r\n");
  assert_int_equal(Status(page), 200);
  assert_true(page.find("Content-Security-Policy") != std::string::npos);
  assert_true(page.find("<canvas") != std::string::npos);
}

void test_a_busy_port_is_named(void** state) {
  (void)state;
  ViewServer a(Options());
  std::string error;
  assert_true(a.Start(&error));
  ViewOptions o = Options();
  o.port = a.port();
  ViewServer b(o);
  assert_false(b.Start(&error));
  assert_true(error.find("--view: cannot listen on 127.0.0.1:" + std::to_string(a.port())) !=
              std::string::npos);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_addresses_parse_and_refuse),
      cmocka_unit_test(test_base64_matches_rfc4648),
      cmocka_unit_test(test_loop_side_before_start_does_nothing),
      cmocka_unit_test(test_stream_sends_the_newest_frame_of_each_channel),
      cmocka_unit_test(test_controls_need_the_token_and_are_bounded),
      cmocka_unit_test(test_a_busy_port_is_named),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
