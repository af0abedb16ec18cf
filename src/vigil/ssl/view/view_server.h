// The live view's server: one web page and a WebSocket stream of the
// tracker's state, from civetweb (Debian's libcivetweb-dev: a small C
// HTTP/WebSocket server with its own threads, no other dependency; it
// compiles in seconds where Boost.Beast or cpp-httplib cost a minute per
// file, and it speaks WebSocket, which cpp-httplib does not).
//
// The tracker thread never waits for a viewer: publish() swaps the newest
// state into a slot under a mutex and wakes the viewers. Each viewer has
// its own sender thread that sends the newest state it has not sent, at
// most max_rate_hz, skipping what it missed, so a slow or stalled browser
// gets fewer frames and delays nobody else. Messages from the page (replay
// controls) reach on_message, on civetweb's thread.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

namespace vigil::view {

struct ViewServerOptions {
  /// ADDR:PORT to listen on; loopback unless the user names another
  /// address. Port 0 picks a free port (url() says which).
  std::string address = "127.0.0.1:8080";
  double max_rate_hz = 60.0;
  int max_viewers = 16;
  /// The page served at "/" (text/html).
  std::string page;
};

struct ViewCounters {
  std::uint64_t published = 0;      // states handed to publish()
  std::uint64_t sent = 0;           // state messages written to viewers, all viewers
  std::uint64_t viewers_total = 0;  // WebSocket connections accepted
  std::uint64_t viewers_refused = 0;
  std::uint64_t not_found = 0;      // HTTP requests for anything but the page and the stream
  std::uint64_t messages_in = 0;    // messages from pages
  int viewers_now = 0;
};

class ViewServer {
 public:
  /// Starts listening. Throws std::runtime_error saying why when it cannot
  /// (address in use, not an address).
  explicit ViewServer(ViewServerOptions options);
  ~ViewServer();
  ViewServer(const ViewServer&) = delete;
  ViewServer& operator=(const ViewServer&) = delete;

  /// The page's address, e.g. http://127.0.0.1:8080/
  std::string url() const;
  /// True when at least one viewer is connected: callers skip encoding
  /// a state nobody will see.
  bool has_viewers() const;
  /// Hands the newest state (a JSON text) to the viewers. Never blocks on
  /// the network.
  void publish(std::string state_json);
  /// Called with each text message a page sends (on a server thread).
  void on_message(std::function<void(const std::string&)> handler);
  ViewCounters counters() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace vigil::view
