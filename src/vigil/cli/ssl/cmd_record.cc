// vigil record: live SSL packets (vision, tracked, referee) into an SSL log
// file, each with its Unix receive time in ns. Nothing received is thrown
// away: a vision payload that does not parse is stored as type 1 (UNKNOWN).
// The file is flushed every half second, so a recorder that is killed loses
// at most the last second; SIGINT / SIGTERM stop it cleanly.
#include "vigil/cli/command_registry.h"
#include "vigil/ssl/sources/log/log_writer.h"
#include "vigil/ssl/sources/net/udp_multicast.h"
#include "vigil/ssl/sources/vision/vision_decode.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace vigil::cli {
namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

constexpr auto kFlushInterval = milliseconds(500);  // half the loss the recorder promises
constexpr auto kMaxWait = milliseconds(100);        // how late a stop signal may be seen
constexpr std::size_t kMaxBatch = 1024;             // datagrams taken per wake-up

struct RecordOptions {
  std::string vision;
  std::string tracked;
  std::string referee;
  std::string iface;
  std::string out;
  double duration_s = 0;
  std::uint64_t max_packets = 0;
};

volatile std::sig_atomic_t g_stop_signal = 0;
extern "C" void on_stop_signal(int signal) { g_stop_signal = signal; }

/// Installs SIGINT / SIGTERM handlers (without SA_RESTART, so poll() returns
/// at once) for the life of the object, then puts the old ones back.
class StopOnSignals {
 public:
  StopOnSignals() {
    g_stop_signal = 0;
    struct sigaction sa {};
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, &old_int_);
    sigaction(SIGTERM, &sa, &old_term_);
  }
  ~StopOnSignals() {
    sigaction(SIGINT, &old_int_, nullptr);
    sigaction(SIGTERM, &old_term_, nullptr);
  }
  StopOnSignals(const StopOnSignals&) = delete;
  StopOnSignals& operator=(const StopOnSignals&) = delete;

 private:
  struct sigaction old_int_ {};
  struct sigaction old_term_ {};
};

/// One socket and what its datagrams become in the log.
struct Source {
  std::string name;  // "vision", "tracked", "referee"
  log::MessageType type;
  std::unique_ptr<net::UdpReceiver> receiver;
};

struct Received {
  net::Datagram datagram;
  std::int32_t type = 0;
};

[[noreturn]] void fail(const std::string& why) {
  std::cerr << "vigil record: " << why << "\n";
  throw CLI::RuntimeError(1);
}

std::vector<Source> open_sources(const RecordOptions& o) {
  struct Wanted {
    const char* name;
    const std::string& endpoint;
    log::MessageType type;
  };
  const Wanted wanted[] = {{"vision", o.vision, log::MessageType::kVision2014},
                           {"tracked", o.tracked, log::MessageType::kTracker2020},
                           {"referee", o.referee, log::MessageType::kRefbox2013}};
  std::vector<Source> sources;
  for (const Wanted& w : wanted) {
    if (w.endpoint.empty()) continue;
    net::ReceiverOptions ro;
    ro.endpoint = net::parse_endpoint(w.endpoint);
    ro.interface = o.iface;
    try {
      sources.push_back({w.name, w.type, std::make_unique<net::UdpReceiver>(ro)});
    } catch (const std::runtime_error& e) {
      fail(std::string("cannot listen for ") + w.name + ": " + e.what());
    }
  }
  return sources;
}

/// The recording loop: every wake-up takes what the sockets hold, writes it
/// in order of arrival and flushes when due.
class Recorder {
 public:
  explicit Recorder(const RecordOptions& o) : o_(o), sources_(open_sources(o)) {
    try {
      // Streamed for hours and flushed: a killed recorder keeps what it wrote.
      writer_ = std::make_unique<log::LogWriter>(o.out, log::LogWriterOptions{.atomic = false});
    } catch (const std::runtime_error& e) {
      fail(e.what());
    }
    for (const auto& s : sources_) receivers_.push_back(s.receiver.get());
  }

  /// Records until a limit or a stop signal; returns what stopped it.
  std::string run() {
    const auto end = start_ + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o_.duration_s));
    auto next_flush = start_ + kFlushInterval;
    while (true) {
      // Read before the round: what was queued when the signal came is kept.
      const int stop_signal = g_stop_signal;
      auto now = Clock::now();
      auto wait = std::min<Clock::duration>(kMaxWait, next_flush - now);
      if (o_.duration_s > 0) wait = std::min<Clock::duration>(wait, end - now);
      if (stop_signal != 0) wait = Clock::duration::zero();
      collect(net::wait_readable(receivers_, std::chrono::ceil<milliseconds>(wait)));
      const bool full = store_batch();
      now = Clock::now();
      if (now >= next_flush) {
        writer_->flush();
        next_flush = now + kFlushInterval;
      }
      if (full) return "--max-packets " + std::to_string(o_.max_packets);
      // After a signal, rounds go on only while the queues still fill a batch.
      if (stop_signal != 0 && batch_.size() < kMaxBatch) return stop_signal == SIGINT ? "SIGINT" : "SIGTERM";
      if (o_.duration_s > 0 && now >= end) {
        std::ostringstream text;
        text << "--duration " << o_.duration_s << " s";
        return text.str();
      }
    }
  }

  void close() { writer_->close(); }

  std::string listening() const {
    std::ostringstream os;
    for (const auto& s : sources_) {
      os << (os.tellp() > 0 ? ", " : "") << s.name << " " << net::to_string(s.receiver->options().endpoint);
    }
    return os.str() + " on " + (o_.iface.empty() ? "any interface" : o_.iface);
  }

  void print_summary(std::ostream& os, const std::string& stopped_by) const {
    const double seconds = std::chrono::duration<double>(Clock::now() - start_).count();
    os << "vigil record: stopped by " << stopped_by << " after " << std::fixed << std::setprecision(2) << seconds
       << " s; " << written_ << " records in " << o_.out << "\n";
    for (int t = 0; t < log::kNumMessageTypes; ++t) {
      const auto n = per_type_[static_cast<std::size_t>(t)];
      if (n != 0) os << "  " << std::left << std::setw(24) << log::message_type_name(t) << std::right << std::setw(10) << n << "\n";
    }
    for (const auto& s : sources_) {
      const auto& c = s.receiver->counters();
      os << "  " << s.name << " " << net::to_string(s.receiver->options().endpoint) << ": " << c.datagrams
         << " received, ";
      if (s.type == log::MessageType::kVision2014) os << c.undecodable << " undecodable (stored as UNKNOWN), ";
      os << c.oversized << " oversized, " << c.dropped << " dropped\n";
    }
  }

 private:
  /// Takes what is queued on the ready sockets, sorted by receive time
  /// (each socket is in order; the sort interleaves them).
  void collect(const std::vector<std::size_t>& ready) {
    batch_.clear();
    for (const std::size_t i : ready) {
      Source& s = sources_[i];
      Received r;
      while (batch_.size() < kMaxBatch && s.receiver->receive(r.datagram, milliseconds(0))) {
        r.type = static_cast<std::int32_t>(s.type);
        if (s.type == log::MessageType::kVision2014 && !ssl::decode_wrapper(r.datagram.payload, wrapper_)) {
          s.receiver->count_undecodable();
          r.type = static_cast<std::int32_t>(log::MessageType::kUnknown);
        }
        batch_.push_back(std::move(r));
      }
    }
    std::stable_sort(batch_.begin(), batch_.end(), [](const Received& a, const Received& b) {
      return a.datagram.receive_time_ns < b.datagram.receive_time_ns;
    });
  }

  /// Writes the batch; true once --max-packets records are written.
  bool store_batch() {
    for (const Received& r : batch_) {
      writer_->write(r.datagram.receive_time_ns, r.type, r.datagram.payload);
      ++per_type_[static_cast<std::size_t>(r.type)];
      if (++written_ == o_.max_packets) return true;
    }
    return false;
  }

  const RecordOptions& o_;
  std::vector<Source> sources_;
  std::vector<net::UdpReceiver*> receivers_;
  std::unique_ptr<log::LogWriter> writer_;
  const Clock::time_point start_ = Clock::now();
  std::array<std::uint64_t, log::kNumMessageTypes> per_type_{};
  std::uint64_t written_ = 0;
  std::vector<Received> batch_;
  SSL_WrapperPacket wrapper_;
};

void run_record(const RecordOptions& o) {
  Recorder recorder(o);
  const StopOnSignals stop_on_signals;  // before the line below, which says a stop is now clean
  // Printed once every socket is bound and joined: from here on nothing sent is missed.
  std::cout << "vigil record: recording " << recorder.listening() << " to " << o.out << " (Ctrl-C stops)"
            << std::endl;
  std::string stopped_by;
  try {
    stopped_by = recorder.run();
    recorder.close();
  } catch (const std::runtime_error& e) {
    recorder.print_summary(std::cerr, "an error");
    fail(e.what());
  }
  recorder.print_summary(std::cout, stopped_by);
}

void setup_record(CLI::App& app) {
  auto o = std::make_shared<RecordOptions>();
  auto* cmd = app.add_subcommand("record", "Record live SSL packets to an SSL log file (receive times in Unix ns)");
  const CLI::Validator endpoint([](const std::string& text) { return net::check_endpoint(text); }, "ADDR:PORT");
  cmd->add_option("--vision", o->vision, "Vision packets, stored as type 4 (e.g. 224.5.23.2:10006)")
      ->required()
      ->check(endpoint);
  cmd->add_option("--tracked", o->tracked, "Tracked frames, stored as type 5 (e.g. 224.5.23.2:10010)")->check(endpoint);
  cmd->add_option("--referee", o->referee, "Referee messages, stored as type 3 (e.g. 224.5.23.1:10003)")
      ->check(endpoint);
  cmd->add_option("--iface", o->iface, "Interface to join the groups on: name (lo, eth0) or IPv4 address");
  cmd->add_option("--out", o->out, "Log file to write (gzip'ed when it ends in .gz)")->required();
  cmd->add_option("--duration", o->duration_s, "Stop after this many seconds (0 = no limit)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--max-packets", o->max_packets, "Stop after this many packets (0 = no limit)");
  cmd->callback([o] { run_record(*o); });
}

VIGIL_REGISTER_COMMAND(setup_record);

}  // namespace
}  // namespace vigil::cli
