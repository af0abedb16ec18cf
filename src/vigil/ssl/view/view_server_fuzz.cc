// libFuzzer: the live view's server, as any browser or anything else on the
// network reaches it: a real server on loopback, and each input sent over
// a real TCP connection. The first byte picks what the rest is:
//   0: the bytes of an HTTP request, as they come;
//   1: a WebSocket message: a proper upgrade of /stream, then the rest as
//      one masked text frame (what the page's controls send);
//   2: raw WebSocket frames after a proper upgrade (lengths, opcodes and
//      masks as they come).
// Every 32 inputs the page must still be served: a server that stopped
// answering is a finding (abort).
#include "vigil/ssl/view/view_server.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

namespace {

int port_of(const std::string& url) { return std::atoi(url.c_str() + url.rfind(':') + 1); }

int connect_to(int port) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    close(fd);
    return -1;
  }
  return fd;
}

void send_all(int fd, const std::string& bytes) {
  for (std::size_t off = 0; off < bytes.size();) {
    const ssize_t n = send(fd, bytes.data() + off, bytes.size() - off, MSG_NOSIGNAL);
    if (n <= 0) return;
    off += static_cast<std::size_t>(n);
  }
}

/// What the server answers within wait_ms (the server may also say nothing).
std::string read_some(int fd, int wait_ms) {
  std::string out;
  char buf[4096];
  pollfd p{fd, POLLIN, 0};
  while (poll(&p, 1, wait_ms) > 0) {
    const ssize_t n = recv(fd, buf, sizeof buf, 0);
    if (n <= 0) break;
    out.append(buf, static_cast<std::size_t>(n));
    if (out.size() > (1u << 20)) break;
    wait_ms = 1;
  }
  return out;
}

const char kUpgrade[] =
    "GET /stream HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
    "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n";

std::string masked_text_frame(const std::string& payload) {
  std::string f;
  f += static_cast<char>(0x81);  // FIN, text
  const std::size_t n = payload.size();
  if (n < 126) {
    f += static_cast<char>(0x80 | n);
  } else {
    f += static_cast<char>(0x80 | 126);
    f += static_cast<char>((n >> 8) & 0xff);
    f += static_cast<char>(n & 0xff);
  }
  const char mask[4] = {0x12, 0x34, 0x56, 0x78};
  f.append(mask, 4);
  for (std::size_t i = 0; i < n; ++i) f += static_cast<char>(payload[i] ^ mask[i % 4]);
  return f;
}

vigil::view::ViewServer& server() {
  static std::unique_ptr<vigil::view::ViewServer> s = [] {
    auto p = std::make_unique<vigil::view::ViewServer>(
        vigil::view::ViewServerOptions{.address = "127.0.0.1:0", .page = "<!doctype html><title>vigil</title>"});
    p->on_message([](const std::string&) {});
    p->publish("{\"t\":0}");
    return p;
  }();
  return *s;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static int inputs = 0;
  const int port = port_of(server().url());
  if (size == 0) return 0;
  const std::string rest(reinterpret_cast<const char*>(data) + 1, size - 1);
  const int fd = connect_to(port);
  if (fd < 0) {
    std::fprintf(stderr, "view_server_fuzz: the server refused a connection\n");
    std::abort();
  }
  switch (data[0] % 3) {
    case 0:
      send_all(fd, rest);
      break;
    case 1:
      send_all(fd, kUpgrade);
      read_some(fd, 20);
      send_all(fd, masked_text_frame(rest.substr(0, 65535)));
      break;
    default:
      send_all(fd, kUpgrade);
      read_some(fd, 20);
      send_all(fd, rest);
      break;
  }
  shutdown(fd, SHUT_WR);
  read_some(fd, 5);
  close(fd);

  if (++inputs % 32 == 0) {
    const int check = connect_to(port);
    if (check >= 0) send_all(check, "GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n");
    const std::string answer = check >= 0 ? read_some(check, 2000) : std::string();
    if (check >= 0) close(check);
    if (answer.rfind("HTTP/1.1 200", 0) != 0) {
      std::fprintf(stderr, "view_server_fuzz: the page is no longer served (answer: %.80s)\n", answer.c_str());
      std::abort();
    }
  }
  return 0;
}
