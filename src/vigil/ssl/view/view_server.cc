#include "vigil/ssl/view/view_server.h"

#include <civetweb.h>
#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <list>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

namespace vigil::view {

namespace {

constexpr int kOpcodeText = 0x1;
constexpr int kOpcodeClose = 0x8;

/// One browser on the stream, with its own sender thread.
struct Viewer {
  mg_connection* conn = nullptr;
  std::thread sender;
  bool closing = false;  // guarded by Impl::mutex
};

}  // namespace

struct ViewServer::Impl {
  ViewServerOptions options;
  mg_context* ctx = nullptr;
  int port = 0;

  mutable std::mutex mutex;
  std::mutex join_mutex;  // a sender is joined once: by its close handler or the destructor
  std::condition_variable changed;
  std::shared_ptr<const std::string> latest;  // newest state
  std::uint64_t latest_seq = 0;
  std::list<Viewer> viewers;
  std::function<void(const std::string&)> handler;
  ViewCounters counters;
  std::atomic<int> viewers_now{0};

  void send_loop(Viewer& v) {
    const auto min_gap = std::chrono::duration<double>(1.0 / options.max_rate_hz);
    auto next = std::chrono::steady_clock::now();
    std::uint64_t sent_seq = 0;
    for (;;) {
      std::shared_ptr<const std::string> msg;
      {
        std::unique_lock lock(mutex);
        changed.wait(lock, [&] { return v.closing || latest_seq != sent_seq; });
        if (v.closing) return;
        msg = latest;
        sent_seq = latest_seq;
      }
      // Blocks only this viewer's thread when its browser reads slowly.
      if (mg_websocket_write(v.conn, kOpcodeText, msg->data(), msg->size()) <= 0) return;
      {
        std::lock_guard lock(mutex);
        ++counters.sent;
      }
      next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(min_gap);
      const auto now = std::chrono::steady_clock::now();
      if (next < now) next = now;
      std::unique_lock lock(mutex);
      if (changed.wait_until(lock, next, [&] { return v.closing; })) return;
    }
  }

  static int on_http(mg_connection* conn, void* cb) {
    auto& self = *static_cast<Impl*>(cb);
    const mg_request_info* ri = mg_get_request_info(conn);
    const bool page = std::strcmp(ri->local_uri, "/") == 0 || std::strcmp(ri->local_uri, "/index.html") == 0;
    const bool get = std::strcmp(ri->request_method, "GET") == 0;
    const bool head = std::strcmp(ri->request_method, "HEAD") == 0;
    if (!page) {
      {
        std::lock_guard lock(self.mutex);
        ++self.counters.not_found;
      }
      mg_send_http_error(conn, 404, "%s", "not found: the live view is at / and its stream at /stream");
      return 404;
    }
    if (!get && !head) {
      mg_send_http_error(conn, 405, "%s", "only GET and HEAD");
      return 405;
    }
    mg_printf(conn,
              "HTTP/1.1 200 OK\r\nContent-Type: text/html; charset=utf-8\r\nContent-Length: %zu\r\n"
              "Cache-Control: no-store\r\nX-Content-Type-Options: nosniff\r\nConnection: close\r\n\r\n",
              self.options.page.size());
    if (get) mg_write(conn, self.options.page.data(), self.options.page.size());
    return 200;
  }

  static int on_ws_connect(const mg_connection*, void* cb) {
    auto& self = *static_cast<Impl*>(cb);
    std::lock_guard lock(self.mutex);
    if (static_cast<int>(self.viewers.size()) >= self.options.max_viewers) {
      ++self.counters.viewers_refused;
      return 1;  // refused
    }
    return 0;
  }

  static void on_ws_ready(mg_connection* conn, void* cb) {
    auto& self = *static_cast<Impl*>(cb);
    std::lock_guard lock(self.mutex);
    Viewer& v = self.viewers.emplace_back();
    v.conn = conn;
    ++self.counters.viewers_total;
    self.viewers_now = static_cast<int>(self.viewers.size());
    mg_set_user_connection_data(conn, &v);
    v.sender = std::thread([&self, &v] { self.send_loop(v); });
  }

  static int on_ws_data(mg_connection*, int bits, char* data, std::size_t len, void* cb) {
    auto& self = *static_cast<Impl*>(cb);
    const int opcode = bits & 0xf;
    if (opcode == kOpcodeClose) return 0;
    if (opcode == kOpcodeText) {
      std::function<void(const std::string&)> handler;
      {
        std::lock_guard lock(self.mutex);
        ++self.counters.messages_in;
        handler = self.handler;
      }
      if (handler && len <= 4096) handler(std::string(data, len));
    }
    return 1;
  }

  static void on_ws_close(const mg_connection* conn, void* cb) {
    auto& self = *static_cast<Impl*>(cb);
    auto* v = static_cast<Viewer*>(mg_get_user_connection_data(conn));
    if (v == nullptr) return;  // refused, never ready
    {
      std::lock_guard lock(self.mutex);
      v->closing = true;
    }
    self.changed.notify_all();
    {
      std::lock_guard join(self.join_mutex);
      if (v->sender.joinable()) v->sender.join();
    }
    std::lock_guard lock(self.mutex);
    self.viewers.remove_if([v](const Viewer& x) { return &x == v; });
    self.viewers_now = static_cast<int>(self.viewers.size());
  }
};

ViewServer::ViewServer(ViewServerOptions options) : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.options = std::move(options);
  if (!(s.options.max_rate_hz > 0.0) || s.options.max_viewers < 1)
    throw std::invalid_argument("live view: max_rate_hz must be > 0 and max_viewers at least 1");
  mg_init_library(MG_FEATURES_WEBSOCKET);
  // Every viewer holds a server thread for its stream; the rest serve pages.
  const std::string threads = std::to_string(s.options.max_viewers + 4);
  const char* opts[] = {"listening_ports", s.options.address.c_str(), "num_threads", threads.c_str(),
                        "request_timeout_ms", "10000", "websocket_timeout_ms", "3600000", nullptr};
  mg_callbacks callbacks{};
  callbacks.log_message = [](const mg_connection*, const char*) { return 1; };  // errors come back as ours
  s.ctx = mg_start(&callbacks, &s, opts);
  if (s.ctx == nullptr)
    throw std::runtime_error(fmt::format("live view: cannot listen on {} (in use, or not ADDR:PORT)", s.options.address));
  mg_set_request_handler(s.ctx, "/", &Impl::on_http, &s);
  mg_set_websocket_handler(s.ctx, "/stream", &Impl::on_ws_connect, &Impl::on_ws_ready, &Impl::on_ws_data,
                           &Impl::on_ws_close, &s);
  mg_server_port ports[4]{};
  const int n = mg_get_server_ports(s.ctx, 4, ports);
  s.port = n > 0 ? ports[0].port : 0;
}

ViewServer::~ViewServer() {
  Impl& s = *impl_;
  // The senders stop before their connections go: mg_stop frees them.
  {
    std::lock_guard lock(s.mutex);
    for (Viewer& v : s.viewers) v.closing = true;
  }
  s.changed.notify_all();
  {
    std::lock_guard join(s.join_mutex);
    std::vector<std::thread> senders;
    {
      std::lock_guard lock(s.mutex);
      for (Viewer& v : s.viewers) senders.push_back(std::move(v.sender));
    }
    for (std::thread& t : senders)
      if (t.joinable()) t.join();
  }
  mg_stop(s.ctx);
}

std::string ViewServer::url() const {
  const std::string& a = impl_->options.address;
  const auto colon = a.rfind(':');
  std::string host = colon == std::string::npos ? "127.0.0.1" : a.substr(0, colon);
  if (host.empty() || host == "0.0.0.0") host = "127.0.0.1";
  return fmt::format("http://{}:{}/", host, impl_->port);
}

bool ViewServer::has_viewers() const { return impl_->viewers_now.load() > 0; }

void ViewServer::publish(std::string state_json) {
  auto msg = std::make_shared<const std::string>(std::move(state_json));
  {
    std::lock_guard lock(impl_->mutex);
    impl_->latest = std::move(msg);
    ++impl_->latest_seq;
    ++impl_->counters.published;
  }
  impl_->changed.notify_all();
}

void ViewServer::on_message(std::function<void(const std::string&)> handler) {
  std::lock_guard lock(impl_->mutex);
  impl_->handler = std::move(handler);
}

ViewCounters ViewServer::counters() const {
  std::lock_guard lock(impl_->mutex);
  ViewCounters c = impl_->counters;
  c.viewers_now = static_cast<int>(impl_->viewers.size());
  return c;
}

}  // namespace vigil::view
