// UDP multicast (or unicast) receiver and sender for SSL traffic. Works on
// loopback: a group 224.x with interface 127.0.0.1 or "lo".
//
// The receiver never blocks forever (receive() takes a timeout) and keeps
// counters for what it had to drop, so a caller can say what was lost.
#pragma once

#include "vigil/core/time.h"

#include <chrono>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace vigil::net {

struct Endpoint {
  std::string address{};  // dotted IPv4, multicast group or unicast address
  std::uint16_t port = 0;
};

/// Parses "ADDR:PORT" (e.g. "224.5.23.2:10006"). Throws std::invalid_argument
/// with a message naming the text and what is wrong.
Endpoint parse_endpoint(std::string_view text);

/// What parse_endpoint would complain about, or "" when text is a valid
/// endpoint (for option validators).
std::string check_endpoint(std::string_view text);

/// "ADDR:PORT".
std::string to_string(const Endpoint& endpoint);

/// True for 224.0.0.0/4 (a group to join), false for unicast addresses.
bool is_multicast(const Endpoint& endpoint);

struct ReceiverCounters {
  std::uint64_t datagrams = 0;   // received and delivered
  std::uint64_t oversized = 0;   // longer than max_datagram_bytes (truncated, dropped)
  std::uint64_t dropped = 0;     // lost to a full socket buffer (SO_RXQ_OVFL); known
                                 // once a datagram queued after the loss is read
  std::uint64_t undecodable = 0; // counted by the caller via count_undecodable()
};

struct ReceiverOptions {
  Endpoint endpoint{};
  /// Interface name ("lo", "eth0") or IPv4 address to join the group on;
  /// empty = the kernel's choice (the route for 224.0.0.0/4, else the
  /// default route). Unused for unicast addresses.
  std::string interface{};
  /// Datagrams longer than this are counted as oversized and dropped.
  std::size_t max_datagram_bytes = 65507;
  /// SO_RCVBUF request; bounds what the kernel queues for us.
  int socket_buffer_bytes = 4 * 1024 * 1024;
};

struct Datagram {
  std::string payload;
  TimeNs receive_time_ns = 0;  // Unix time, ns (CLOCK_REALTIME at receipt)
  std::string sender;          // "ADDR:PORT" of the sender
};

/// Several receivers may share a multicast group and port (SO_REUSEADDR and
/// SO_REUSEPORT); each gets its own copy of every datagram. A unicast
/// address binds to itself (127.0.0.1:PORT) and is not meant to be shared.
/// Receive times come from the kernel (SO_TIMESTAMPNS) where it gives them.
class UdpReceiver {
 public:
  /// Binds and joins the group. Throws std::runtime_error naming the
  /// endpoint, interface and OS error on failure.
  explicit UdpReceiver(ReceiverOptions options);
  ~UdpReceiver();
  UdpReceiver(const UdpReceiver&) = delete;
  UdpReceiver& operator=(const UdpReceiver&) = delete;

  /// Waits up to timeout for one datagram. Returns false on timeout (or when
  /// a signal interrupted the wait). Oversized datagrams are counted and
  /// skipped; the wait goes on for the rest of the timeout. A timeout of 0
  /// only takes what is already queued.
  bool receive(Datagram& out, std::chrono::milliseconds timeout);
  void count_undecodable() { ++counters_.undecodable; }
  const ReceiverCounters& counters() const { return counters_; }
  const ReceiverOptions& options() const { return options_; }

  /// The receive buffer the kernel granted (may be less than requested).
  int socket_buffer_bytes() const { return granted_buffer_bytes_; }
  /// The socket, for poll() over several receivers (see wait_readable).
  int native_handle() const { return fd_; }

 private:
  int fd_ = -1;
  ReceiverOptions options_;
  ReceiverCounters counters_;
  std::string buffer_;
  int granted_buffer_bytes_ = 0;
};

/// Waits up to timeout until one of the receivers has a datagram queued.
/// Returns the indices of the readable ones; empty on timeout or when a
/// signal interrupted the wait (so a caller can check its stop flag).
std::vector<std::size_t> wait_readable(std::span<UdpReceiver* const> receivers,
                                       std::chrono::milliseconds timeout);

struct SenderOptions {
  Endpoint endpoint{};
  std::string interface{};  // outgoing multicast interface; empty = default
  int ttl = 1;
  bool loopback = true;   // IP_MULTICAST_LOOP, so local receivers hear us
};

class UdpSender {
 public:
  explicit UdpSender(SenderOptions options);
  ~UdpSender();
  UdpSender(const UdpSender&) = delete;
  UdpSender& operator=(const UdpSender&) = delete;

  /// Sends one datagram; returns false (and counts) if the OS refused it.
  bool send(std::string_view payload);
  std::uint64_t sent() const { return sent_; }
  std::uint64_t failed() const { return failed_; }
  /// The OS error of the last failed send ("" if none failed yet).
  const std::string& last_error() const { return last_error_; }

 private:
  int fd_ = -1;
  SenderOptions options_;
  std::uint64_t sent_ = 0;
  std::uint64_t failed_ = 0;
  std::string last_error_;
  std::uint32_t dest_addr_ = 0;  // network byte order
};

}  // namespace vigil::net
