#include "vigil/ssl/sources/net/udp_multicast.h"

#include <arpa/inet.h>
#include <net/if.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <ctime>
#include <stdexcept>
#include <utility>

namespace vigil::net {
namespace {

// --- parsing ----------------------------------------------------------------

[[noreturn]] void bad_endpoint(std::string_view text, const std::string& why) {
  throw std::invalid_argument("invalid endpoint \"" + std::string(text) + "\": " + why);
}

bool all_digits(std::string_view s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

/// Strict dotted-quad check: four decimal parts 0..255 without leading
/// zeros (which some parsers read as octal), nothing else.
bool is_dotted_ipv4(std::string_view s) {
  int parts = 0;
  while (true) {
    const auto dot = s.find('.');
    const auto part = s.substr(0, dot);
    if (!all_digits(part) || part.size() > 3 || (part.size() > 1 && part[0] == '0')) return false;
    int value = 0;
    std::from_chars(part.data(), part.data() + part.size(), value);
    if (value > 255) return false;
    ++parts;
    if (dot == std::string_view::npos) break;
    s.remove_prefix(dot + 1);
  }
  return parts == 4;
}

in_addr to_in_addr(const std::string& address) {
  in_addr a{};
  if (!is_dotted_ipv4(address) || ::inet_pton(AF_INET, address.c_str(), &a) != 1) {
    throw std::invalid_argument("\"" + address + "\" is not a dotted IPv4 address (e.g. 224.5.23.2)");
  }
  return a;
}

std::string errno_text(int err) { return std::strerror(err); }

// --- sockets ----------------------------------------------------------------

/// Closes a descriptor unless released, so constructors that throw leak nothing.
class FdGuard {
 public:
  explicit FdGuard(int fd) : fd_(fd) {}
  ~FdGuard() {
    if (fd_ >= 0) ::close(fd_);
  }
  FdGuard(const FdGuard&) = delete;
  FdGuard& operator=(const FdGuard&) = delete;
  int get() const { return fd_; }
  int release() { return std::exchange(fd_, -1); }

 private:
  int fd_;
};

/// What a socket says about itself in error messages.
std::string describe(std::string_view role, const Endpoint& e, const std::string& iface) {
  return std::string(role) + " " + to_string(e) + " on interface " + (iface.empty() ? "(any)" : iface);
}

[[noreturn]] void os_error(const std::string& who, const std::string& what, int err,
                           const std::string& hint = {}) {
  std::string message = who + ": " + what + ": " + errno_text(err);
  if (!hint.empty()) message += " (" + hint + ")";
  throw std::runtime_error(message);
}

/// The endpoint as a socket address; a malformed one is an error of `who`.
sockaddr_in socket_address(const Endpoint& e, const std::string& who) {
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_port = htons(e.port);
  try {
    sa.sin_addr = to_in_addr(e.address);
  } catch (const std::invalid_argument& error) {
    throw std::runtime_error(who + ": " + error.what());
  }
  return sa;
}

int open_udp_socket(const std::string& who) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) os_error(who, "cannot create socket", errno);
  return fd;
}

/// The interface to join on or send from: by index when named, by address
/// when given as an IPv4 address, neither (kernel's choice) when empty.
struct Interface {
  in_addr address{};  // INADDR_ANY when unknown
  int index = 0;      // 0 when unknown
};

Interface resolve_interface(const std::string& iface, const std::string& who) {
  Interface out;
  out.address.s_addr = htonl(INADDR_ANY);
  if (iface.empty()) return out;
  if (is_dotted_ipv4(iface)) {
    ::inet_pton(AF_INET, iface.c_str(), &out.address);
    return out;
  }
  if (iface.size() >= IFNAMSIZ) {
    throw std::runtime_error(who + ": interface name \"" + iface + "\" is too long");
  }
  const unsigned index = ::if_nametoindex(iface.c_str());
  if (index == 0) {
    os_error(who, "no interface named \"" + iface + "\" (see `ip link`; or give its IPv4 address)", errno);
  }
  out.index = static_cast<int>(index);
  // The interface's IPv4 address, where it has one (the index alone suffices
  // on Linux; the address helps where ip_mreqn is read by address).
  FdGuard probe(::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0));  // may fail: then by index only
  if (probe.get() >= 0) {
    ifreq req{};
    std::memcpy(req.ifr_name, iface.c_str(), iface.size());
    if (::ioctl(probe.get(), SIOCGIFADDR, &req) == 0 && req.ifr_addr.sa_family == AF_INET) {
      sockaddr_in sin{};
      std::memcpy(&sin, &req.ifr_addr, sizeof sin);
      out.address = sin.sin_addr;
    }
  }
  return out;
}

ip_mreqn make_mreqn(in_addr group, const Interface& iface) {
  ip_mreqn m{};
  m.imr_multiaddr = group;
  m.imr_address = iface.address;
  m.imr_ifindex = iface.index;
  return m;
}

void set_int_option(int fd, int level, int name, int value, const std::string& who, const char* what) {
  if (::setsockopt(fd, level, name, &value, sizeof value) != 0) os_error(who, what, errno);
}

int get_int_option(int fd, int level, int name) {
  int value = 0;
  socklen_t len = sizeof value;
  if (::getsockopt(fd, level, name, &value, &len) != 0) return 0;
  return value;
}

constexpr const char* kJoinHint =
    "check that the interface exists, is up and can do multicast (`ip link set IF multicast on` as "
    "root); with no interface the kernel needs a route for 224.0.0.0/4 (`ip route add 224.0.0.0/4 "
    "dev IF`); a unicast address needs no join";

TimeNs realtime_now_ns() {
  timespec ts{};
  ::clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<TimeNs>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

int poll_timeout_ms(std::chrono::steady_clock::duration remaining) {
  if (remaining <= std::chrono::steady_clock::duration::zero()) return 0;
  // Round up so a wait never ends just before the deadline and spins.
  const auto ms = std::chrono::ceil<std::chrono::milliseconds>(remaining).count();
  return static_cast<int>(std::min<std::int64_t>(ms, 1 << 30));
}

}  // namespace

// --- endpoints --------------------------------------------------------------

Endpoint parse_endpoint(std::string_view text) {
  const auto colon = text.rfind(':');
  if (colon == std::string_view::npos) bad_endpoint(text, "expected ADDR:PORT, e.g. 224.5.23.2:10006");
  const auto address = text.substr(0, colon);
  const auto port_text = text.substr(colon + 1);
  if (address.empty()) bad_endpoint(text, "the address before ':' is missing");
  if (!is_dotted_ipv4(address)) {
    bad_endpoint(text, "address \"" + std::string(address) + "\" is not a dotted IPv4 address (e.g. 224.5.23.2)");
  }
  if (port_text.empty()) bad_endpoint(text, "the port after ':' is missing");
  if (!all_digits(port_text)) bad_endpoint(text, "port \"" + std::string(port_text) + "\" is not a number");
  unsigned long port = 0;
  const auto [end, ec] = std::from_chars(port_text.data(), port_text.data() + port_text.size(), port);
  if (ec != std::errc{} || end != port_text.data() + port_text.size() || port < 1 || port > 65535) {
    bad_endpoint(text, "port " + std::string(port_text) + " is outside 1..65535");
  }
  return Endpoint{std::string(address), static_cast<std::uint16_t>(port)};
}

std::string check_endpoint(std::string_view text) {
  try {
    parse_endpoint(text);
    return {};
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
}

std::string to_string(const Endpoint& endpoint) {
  return endpoint.address + ":" + std::to_string(endpoint.port);
}

bool is_multicast(const Endpoint& endpoint) {
  if (!is_dotted_ipv4(endpoint.address)) return false;
  return IN_MULTICAST(ntohl(to_in_addr(endpoint.address).s_addr));
}

// --- receiver ---------------------------------------------------------------

UdpReceiver::UdpReceiver(ReceiverOptions options) : options_(std::move(options)) {
  const auto who = describe("UDP receiver", options_.endpoint, options_.interface);
  const sockaddr_in bind_addr = socket_address(options_.endpoint, who);
  const bool multicast = IN_MULTICAST(ntohl(bind_addr.sin_addr.s_addr));
  const Interface iface = resolve_interface(options_.interface, who);
  FdGuard fd(open_udp_socket(who));

  // Several receivers (a tracker, a recorder, a viewer) share one group and
  // port. SO_REUSEPORT would load-balance unicast datagrams between sockets,
  // so it is only set where every socket gets its own copy: multicast.
  set_int_option(fd.get(), SOL_SOCKET, SO_REUSEADDR, 1, who, "cannot set SO_REUSEADDR");
#ifdef SO_REUSEPORT
  if (multicast) set_int_option(fd.get(), SOL_SOCKET, SO_REUSEPORT, 1, who, "cannot set SO_REUSEPORT");
#endif

  if (options_.socket_buffer_bytes > 0) {
    const int want = options_.socket_buffer_bytes;
    ::setsockopt(fd.get(), SOL_SOCKET, SO_RCVBUF, &want, sizeof want);  // capped by rmem_max
#ifdef SO_RCVBUFFORCE
    // Linux reports twice the granted size; ask past rmem_max if allowed.
    if (get_int_option(fd.get(), SOL_SOCKET, SO_RCVBUF) < want) {
      ::setsockopt(fd.get(), SOL_SOCKET, SO_RCVBUFFORCE, &want, sizeof want);
    }
#endif
  }
  granted_buffer_bytes_ = get_int_option(fd.get(), SOL_SOCKET, SO_RCVBUF);
#ifdef SO_RXQ_OVFL
  set_int_option(fd.get(), SOL_SOCKET, SO_RXQ_OVFL, 1, who, "cannot set SO_RXQ_OVFL");
#endif
#ifdef SO_TIMESTAMPNS
  set_int_option(fd.get(), SOL_SOCKET, SO_TIMESTAMPNS, 1, who, "cannot set SO_TIMESTAMPNS");
#endif

  // Binding to the group (Linux) keeps out datagrams for other groups that
  // happen to use the same port; a unicast address binds to itself.
  if (::bind(fd.get(), reinterpret_cast<const sockaddr*>(&bind_addr), sizeof bind_addr) != 0) {
    os_error(who, "cannot bind", errno);
  }
  if (multicast) {
    const ip_mreqn join = make_mreqn(bind_addr.sin_addr, iface);
    if (::setsockopt(fd.get(), IPPROTO_IP, IP_ADD_MEMBERSHIP, &join, sizeof join) != 0) {
      os_error(who, "cannot join multicast group " + options_.endpoint.address, errno, kJoinHint);
    }
  }
  buffer_.resize(options_.max_datagram_bytes);
  fd_ = fd.release();
}

UdpReceiver::~UdpReceiver() {
  if (fd_ >= 0) ::close(fd_);
}

bool UdpReceiver::receive(Datagram& out, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  alignas(cmsghdr) char control[CMSG_SPACE(sizeof(std::uint32_t)) + CMSG_SPACE(sizeof(timespec)) + 64];
  while (true) {
    sockaddr_in from{};
    iovec iov{buffer_.data(), buffer_.size()};
    msghdr msg{};
    msg.msg_name = &from;
    msg.msg_namelen = sizeof from;
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof control;
    const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
    if (n >= 0) {
      TimeNs stamp = 0;
      for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
        if (c->cmsg_level != SOL_SOCKET) continue;
#ifdef SO_RXQ_OVFL
        if (c->cmsg_type == SO_RXQ_OVFL) {
          std::uint32_t drops = 0;  // cumulative count for this socket
          std::memcpy(&drops, CMSG_DATA(c), sizeof drops);
          counters_.dropped = std::max<std::uint64_t>(counters_.dropped, drops);
        }
#endif
#ifdef SO_TIMESTAMPNS
        if (c->cmsg_type == SO_TIMESTAMPNS) {  // kernel receive time, CLOCK_REALTIME
          timespec ts{};
          std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
          stamp = static_cast<TimeNs>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
        }
#endif
      }
      if ((msg.msg_flags & MSG_TRUNC) != 0) {
        ++counters_.oversized;  // a cut datagram is worse than none: drop it
        continue;
      }
      out.payload.assign(buffer_.data(), static_cast<std::size_t>(n));
      out.receive_time_ns = stamp != 0 ? stamp : realtime_now_ns();
      char text[INET_ADDRSTRLEN] = {};
      ::inet_ntop(AF_INET, &from.sin_addr, text, sizeof text);
      out.sender = std::string(text) + ":" + std::to_string(ntohs(from.sin_port));
      ++counters_.datagrams;
      return true;
    }
    if (errno == EINTR) return false;
    if (errno != EAGAIN && errno != EWOULDBLOCK) {
      os_error(describe("UDP receiver", options_.endpoint, options_.interface), "receive failed", errno);
    }
    const int wait_ms = poll_timeout_ms(deadline - std::chrono::steady_clock::now());
    if (wait_ms == 0) return false;
    pollfd p{fd_, POLLIN, 0};
    const int ready = ::poll(&p, 1, wait_ms);
    if (ready == 0 || (ready < 0 && errno == EINTR)) return false;
    if (ready < 0) {
      os_error(describe("UDP receiver", options_.endpoint, options_.interface), "poll failed", errno);
    }
  }
}

std::vector<std::size_t> wait_readable(std::span<UdpReceiver* const> receivers,
                                       std::chrono::milliseconds timeout) {
  std::vector<pollfd> fds;
  fds.reserve(receivers.size());
  for (const auto* r : receivers) fds.push_back(pollfd{r->native_handle(), POLLIN, 0});
  std::vector<std::size_t> ready;
  const int n = ::poll(fds.data(), fds.size(), poll_timeout_ms(timeout));
  if (n < 0 && errno != EINTR) throw std::runtime_error("poll over UDP receivers failed: " + errno_text(errno));
  for (std::size_t i = 0; n > 0 && i < fds.size(); ++i) {
    if ((fds[i].revents & (POLLIN | POLLERR)) != 0) ready.push_back(i);
  }
  return ready;
}

// --- sender -----------------------------------------------------------------

UdpSender::UdpSender(SenderOptions options) : options_(std::move(options)) {
  const auto who = describe("UDP sender", options_.endpoint, options_.interface);
  const sockaddr_in to = socket_address(options_.endpoint, who);
  FdGuard fd(open_udp_socket(who));
  if (IN_MULTICAST(ntohl(to.sin_addr.s_addr))) {
    if (!options_.interface.empty()) {
      const ip_mreqn via = make_mreqn(in_addr{}, resolve_interface(options_.interface, who));
      if (::setsockopt(fd.get(), IPPROTO_IP, IP_MULTICAST_IF, &via, sizeof via) != 0) {
        os_error(who, "cannot set the outgoing multicast interface", errno);
      }
    }
    set_int_option(fd.get(), IPPROTO_IP, IP_MULTICAST_TTL, options_.ttl, who, "cannot set IP_MULTICAST_TTL");
    set_int_option(fd.get(), IPPROTO_IP, IP_MULTICAST_LOOP, options_.loopback ? 1 : 0, who,
                   "cannot set IP_MULTICAST_LOOP");
  } else {
    set_int_option(fd.get(), IPPROTO_IP, IP_TTL, std::max(options_.ttl, 1), who, "cannot set IP_TTL");
  }
  // Not connected: a connected UDP socket would report a closed unicast port
  // (ICMP) as an error on the next, unrelated send.
  dest_addr_ = to.sin_addr.s_addr;
  fd_ = fd.release();
}

UdpSender::~UdpSender() {
  if (fd_ >= 0) ::close(fd_);
}

bool UdpSender::send(std::string_view payload) {
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(options_.endpoint.port);
  to.sin_addr.s_addr = dest_addr_;
  while (true) {
    const ssize_t n = ::sendto(fd_, payload.data(), payload.size(), 0, reinterpret_cast<const sockaddr*>(&to),
                               sizeof to);
    if (n >= 0 && static_cast<std::size_t>(n) == payload.size()) {
      ++sent_;
      return true;
    }
    if (n < 0 && errno == EINTR) continue;
    last_error_ = n < 0 ? errno_text(errno) : "short send";
    ++failed_;
    return false;
  }
}

}  // namespace vigil::net
