// vigil play: send the vision packets of an SSL log file over UDP with their
// original timing (receive-time deltas scaled by 1/speed). A truncated or
// corrupt log plays every good record before the problem and then says where
// it stopped. SIGINT / SIGTERM stop the player, which still prints its summary.
#include "vigil/cli/command_registry.h"
#include "vigil/ssl/sources/log/log_reader.h"
#include "vigil/ssl/sources/net/udp_multicast.h"

#include <signal.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <ctime>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace vigil::cli {
namespace {

using Clock = std::chrono::steady_clock;

struct PlayOptions {
  std::string file;
  std::string to;
  std::string iface;
  double speed = 1.0;
  bool loop = false;
  std::vector<std::int32_t> types{2, 4};
};

/// Blocks SIGINT and SIGTERM while it lives and takes them synchronously:
/// the player sleeps in sigtimedwait(), so a stop signal ends a wait at once
/// and no handler is needed.
class SignalGate {
 public:
  SignalGate() {
    sigemptyset(&set_);
    sigaddset(&set_, SIGINT);
    sigaddset(&set_, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &set_, &old_mask_);
  }
  ~SignalGate() {
    check();  // take a signal that came in late, rather than die of it here
    pthread_sigmask(SIG_SETMASK, &old_mask_, nullptr);
  }
  SignalGate(const SignalGate&) = delete;
  SignalGate& operator=(const SignalGate&) = delete;

  /// Sleeps until t; returns false when a stop signal came first.
  bool sleep_until(Clock::time_point t) { return wait([t] { return t - Clock::now(); }); }
  /// Without waiting: false when a stop signal is pending or came before.
  bool check() { return wait([] { return Clock::duration::zero(); }); }
  int signal() const { return signal_; }

 private:
  template <typename Left>
  bool wait(Left left_now) {
    while (signal_ == 0) {
      const auto left = std::max(left_now(), Clock::duration::zero());
      const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(left).count();
      const timespec ts{static_cast<std::time_t>(ns / 1'000'000'000), static_cast<long>(ns % 1'000'000'000)};
      const int got = sigtimedwait(&set_, nullptr, &ts);
      if (got > 0) {
        signal_ = got;
      } else if (left == Clock::duration::zero()) {
        break;  // looked once more: nothing pending
      }
    }
    return signal_ == 0;
  }

  sigset_t set_{};
  sigset_t old_mask_{};
  int signal_ = 0;
};

struct Totals {
  std::map<std::int32_t, std::uint64_t> sent;     // by message type
  std::map<std::int32_t, std::uint64_t> skipped;  // not among --types
  std::uint64_t passes = 0;
  std::optional<log::LogProblem> problem;  // the first pass's, if any
};

[[noreturn]] void fail(const std::string& why) {
  std::cerr << "vigil play: " << why << "\n";
  throw CLI::RuntimeError(1);
}

std::uint64_t total(const std::map<std::int32_t, std::uint64_t>& counts) {
  std::uint64_t n = 0;
  for (const auto& [type, count] : counts) n += count;
  return n;
}

/// Plays one pass over the file; returns the number of records sent.
std::uint64_t play_pass(log::LogReader& reader, const PlayOptions& o, net::UdpSender& sender, SignalGate& gate,
                        Totals& totals) {
  log::LogRecord record;
  std::uint64_t sent = 0;
  bool have_base = false;
  TimeNs base_ns = 0;
  TimeNs previous_ns = 0;
  Clock::time_point base_wall;
  while (reader.next(record)) {
    if (std::find(o.types.begin(), o.types.end(), record.type) == o.types.end()) {
      ++totals.skipped[record.type];
      continue;
    }
    if (o.speed > 0) {
      // Time running backwards (a merged or restarted log) starts a new base
      // instead of sending everything until it catches up.
      if (!have_base || record.receive_time_ns < previous_ns) {
        have_base = true;
        base_ns = record.receive_time_ns;
        base_wall = Clock::now();
      }
      previous_ns = record.receive_time_ns;
      const std::chrono::duration<double> offset(ns_to_s(record.receive_time_ns - base_ns) / o.speed);
      if (!gate.sleep_until(base_wall + std::chrono::duration_cast<Clock::duration>(offset))) break;
    } else if (!gate.check()) {
      break;
    }
    if (sender.send(record.payload)) {
      ++totals.sent[record.type];
      ++sent;
    }
  }
  if (reader.problem() && !totals.problem) totals.problem = reader.problem();
  ++totals.passes;
  return sent;
}

std::string counts_text(const std::map<std::int32_t, std::uint64_t>& counts) {
  std::ostringstream os;
  for (const auto& [type, count] : counts) {
    os << (os.tellp() > 0 ? ", " : "") << log::message_type_name(type) << " " << count;
  }
  return os.str();
}

void print_summary(const PlayOptions& o, const net::UdpSender& sender, const Totals& t, double seconds,
                   int signal) {
  std::cout << "vigil play: sent " << total(t.sent) << " records to " << o.to << " in " << std::fixed
            << std::setprecision(2) << seconds << " s (" << t.passes << (t.passes == 1 ? " pass" : " passes")
            << ", speed " << std::defaultfloat << o.speed << (o.speed == 0 ? " = as fast as possible" : "") << ")"
            << (signal != 0 ? (signal == SIGINT ? ", stopped by SIGINT" : ", stopped by SIGTERM") : "") << "\n";
  for (const auto& [type, count] : t.sent) {
    std::cout << "  " << std::left << std::setw(24) << log::message_type_name(type) << std::right << std::setw(10)
              << count << "\n";
  }
  if (!t.skipped.empty()) {
    std::cout << "  skipped " << total(t.skipped) << " records of other types (" << counts_text(t.skipped) << ")\n";
  }
  std::cout << "  send failures: " << sender.failed();
  if (sender.failed() > 0) std::cout << " (last: " << sender.last_error() << ")";
  std::cout << "\n" << std::flush;
  if (t.problem) {
    std::cerr << "vigil play: warning: " << o.file << " is damaged at byte " << t.problem->offset << ": "
              << t.problem->message << "; every record before it was played\n";
  }
}

void run_play(const PlayOptions& o) {
  std::unique_ptr<net::UdpSender> sender;
  try {
    net::SenderOptions so;
    so.endpoint = net::parse_endpoint(o.to);
    so.interface = o.iface;
    sender = std::make_unique<net::UdpSender>(so);
  } catch (const std::exception& e) {
    fail(e.what());
  }
  Totals totals;
  const auto start = Clock::now();
  {
    SignalGate gate;
    while (true) {
      std::unique_ptr<log::LogReader> reader;
      try {
        reader = std::make_unique<log::LogReader>(o.file);
      } catch (const std::runtime_error& e) {
        fail(e.what());
      }
      const std::uint64_t sent = play_pass(*reader, o, *sender, gate, totals);
      // A pass that sent nothing would only spin: --loop needs something to play.
      if (!o.loop || sent == 0 || gate.signal() != 0) break;
    }
    print_summary(o, *sender, totals, std::chrono::duration<double>(Clock::now() - start).count(), gate.signal());
  }
  if (total(totals.sent) == 0) {
    std::ostringstream wanted;
    for (const auto type : o.types) wanted << (wanted.tellp() > 0 ? "," : "") << type;
    if (sender->failed() > 0) fail("no packet could be sent to " + o.to + ": " + sender->last_error());
    if (totals.problem && total(totals.skipped) == 0) fail(o.file + " holds no readable record");
    fail("nothing to play: " + o.file + " holds no records of types " + wanted.str() + " (see --types)");
  }
}

void setup_play(CLI::App& app) {
  auto o = std::make_shared<PlayOptions>();
  auto* cmd = app.add_subcommand("play", "Send the packets of an SSL log over UDP with their original timing");
  cmd->add_option("file", o->file, "SSL log file (plain or gzip'ed)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--to", o->to, "Destination ADDR:PORT (e.g. 224.5.23.2:10006, or a unicast address)")
      ->required()
      ->check(CLI::Validator([](const std::string& text) { return net::check_endpoint(text); }, "ADDR:PORT"));
  cmd->add_option("--iface", o->iface, "Outgoing multicast interface: name (lo, eth0) or IPv4 address");
  cmd->add_option("--speed", o->speed, "Time scale: 2 = twice as fast, 0 = as fast as possible")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_flag("--loop", o->loop, "Start again at the end until stopped (Ctrl-C)");
  cmd->add_option("--types", o->types, "Message types to send, comma-separated (4 = SSL_VISION_2014, 2 = 2010)")
      ->delimiter(',')
      ->check(CLI::Range(0, 255))
      ->capture_default_str();
  cmd->callback([o] { run_play(*o); });
}

VIGIL_REGISTER_COMMAND(setup_play);

}  // namespace
}  // namespace vigil::cli
