// Synthetic SSL packets and logs for tests and benchmarks (header only, not
// part of any library): grSim-like detection frames, geometry with
// calibrations and ball models, a legacy wrapper and a tracked frame.
#pragma once

#include "ssl_tracked.pb.h"
#include "ssl_vision_legacy.pb.h"
#include "ssl_vision_wrapper.pb.h"
#include "vigil/core/time.h"
#include "vigil/ssl/sources/log/log_reader.h"
#include "vigil/ssl/sources/log/log_writer.h"

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <random>
#include <string>
#include <vector>

namespace vigil::log::samples {

/// One camera's detection frame with robots_per_team robots of each team and
/// `balls` balls at random positions (mm), as grSim would send it.
inline SSL_WrapperPacket detection_packet(std::uint32_t camera_id, std::uint32_t frame, TimeS t_capture_s,
                                          int robots_per_team, int balls, std::mt19937& rng) {
  std::uniform_real_distribution<float> x_mm(-6000, 6000), y_mm(-4500, 4500), angle(-3.14f, 3.14f);
  SSL_WrapperPacket p;
  SSL_DetectionFrame& d = *p.mutable_detection();
  d.set_frame_number(frame);
  d.set_t_capture(t_capture_s);
  d.set_t_sent(t_capture_s + 0.001);
  d.set_camera_id(camera_id);
  for (int i = 0; i < balls; ++i) {
    auto& b = *d.add_balls();
    b.set_confidence(0.9f);
    b.set_area(78);
    b.set_x(x_mm(rng));
    b.set_y(y_mm(rng));
    b.set_pixel_x(b.x());
    b.set_pixel_y(b.y());
  }
  for (int team = 0; team < 2; ++team) {
    for (int i = 0; i < robots_per_team; ++i) {
      auto& r = team == 0 ? *d.add_robots_yellow() : *d.add_robots_blue();
      r.set_confidence(1.0f);
      r.set_robot_id(static_cast<std::uint32_t>(i));
      r.set_x(x_mm(rng));
      r.set_y(y_mm(rng));
      r.set_orientation(angle(rng));
      r.set_pixel_x(r.x());
      r.set_pixel_y(r.y());
      r.set_height(150);
    }
  }
  return p;
}

/// Field geometry (Division A), one calibration per camera and both ball models.
inline SSL_WrapperPacket geometry_packet(int cameras) {
  SSL_WrapperPacket p;
  SSL_GeometryData& g = *p.mutable_geometry();
  SSL_GeometryFieldSize& f = *g.mutable_field();
  f.set_field_length(12000);
  f.set_field_width(9000);
  f.set_goal_width(1800);
  f.set_goal_depth(180);
  f.set_boundary_width(300);
  auto& line = *f.add_field_lines();
  line.set_name("TopTouchLine");
  line.mutable_p1()->set_x(-6000);
  line.mutable_p1()->set_y(4500);
  line.mutable_p2()->set_x(6000);
  line.mutable_p2()->set_y(4500);
  line.set_thickness(10);
  line.set_type(TopTouchLine);
  auto& arc = *f.add_field_arcs();
  arc.set_name("CenterCircle");
  arc.mutable_center()->set_x(0);
  arc.mutable_center()->set_y(0);
  arc.set_radius(500);
  arc.set_a1(0);
  arc.set_a2(6.2831853f);
  arc.set_thickness(10);
  for (int i = 0; i < cameras; ++i) {
    auto& c = *g.add_calib();
    c.set_camera_id(static_cast<std::uint32_t>(i));
    c.set_focal_length(500);
    c.set_principal_point_x(390);
    c.set_principal_point_y(290);
    c.set_distortion(0);
    c.set_q0(0.7f);
    c.set_q1(-0.7f);
    c.set_q2(0);
    c.set_q3(0);
    c.set_tx(0);
    c.set_ty(0);
    c.set_tz(3500);
  }
  auto& models = *g.mutable_models();
  models.mutable_straight_two_phase()->set_acc_slide(-3.0);
  models.mutable_straight_two_phase()->set_acc_roll(-0.26);
  models.mutable_straight_two_phase()->set_k_switch(0.64);
  models.mutable_chip_fixed_loss()->set_damping_xy_first_hop(0.8);
  models.mutable_chip_fixed_loss()->set_damping_xy_other_hops(0.85);
  models.mutable_chip_fixed_loss()->set_damping_z(0.47);
  return p;
}

/// A 2010 wrapper with a detection and the legacy field geometry.
inline RoboCup2014Legacy::Geometry::SSL_WrapperPacket legacy_packet(std::mt19937& rng) {
  RoboCup2014Legacy::Geometry::SSL_WrapperPacket p;
  *p.mutable_detection() = detection_packet(1, 7, 12.5, 2, 1, rng).detection();
  auto& f = *p.mutable_geometry()->mutable_field();
  f.set_line_width(10);
  f.set_field_length(6050);
  f.set_field_width(4050);
  f.set_boundary_width(250);
  f.set_referee_width(425);
  f.set_goal_width(700);
  f.set_goal_depth(180);
  f.set_goal_wall_width(20);
  f.set_center_circle_radius(500);
  f.set_defense_radius(500);
  f.set_defense_stretch(350);
  f.set_free_kick_from_defense_dist(200);
  f.set_penalty_spot_from_field_line_dist(750);
  f.set_penalty_line_from_spot_dist(400);
  return p;
}

/// A tracked frame with one ball and one robot (SI units).
inline tracked::TrackerWrapperPacket tracker_packet(std::uint32_t frame, TimeS timestamp_s) {
  tracked::TrackerWrapperPacket p;
  p.set_uuid("0b4c6c2e-vigil-test");
  p.set_source_name("vigil");
  auto& f = *p.mutable_tracked_frame();
  f.set_frame_number(frame);
  f.set_timestamp(timestamp_s);
  auto& ball = *f.add_balls();
  ball.mutable_pos()->set_x(1.0f);
  ball.mutable_pos()->set_y(-0.5f);
  ball.mutable_pos()->set_z(0.0f);
  auto& robot = *f.add_robots();
  robot.mutable_robot_id()->set_id(3);
  robot.mutable_robot_id()->set_team(tracked::BLUE);
  robot.mutable_pos()->set_x(-2.0f);
  robot.mutable_pos()->set_y(1.0f);
  robot.set_orientation(0.5f);
  f.add_capabilities(tracked::CAPABILITY_DETECT_MULTIPLE_BALLS);
  return p;
}

struct Record {
  TimeNs receive_time_ns = 0;
  std::int32_t type = 0;
  std::string payload;
};

/// One record of every type 0..5 (BLANK with an empty payload, UNKNOWN and
/// REFBOX with opaque bytes), receive times 1 ms apart.
inline std::vector<Record> every_type_records() {
  std::mt19937 rng(7);
  const TimeNs t0 = 1'700'000'000'000'000'000;
  return {
      {t0, 0, ""},
      {t0 + 1'000'000, 1, std::string("\x08\x01\x10\x02", 4)},
      {t0 + 2'000'000, 2, legacy_packet(rng).SerializeAsString()},
      {t0 + 3'000'000, 3, std::string("referee\0bytes", 13)},
      {t0 + 4'000'000, 4, detection_packet(0, 100, 1.5, 8, 2, rng).SerializeAsString()},
      {t0 + 5'000'000, 5, tracker_packet(42, 1.6).SerializeAsString()},
      {t0 + 6'000'000, 4, geometry_packet(4).SerializeAsString()},
  };
}

inline void write_records(const std::string& path, const std::vector<Record>& records, LogWriterOptions options = {}) {
  LogWriter w(path, options);
  for (const auto& r : records) w.write(r.receive_time_ns, r.type, r.payload);
  w.close();
}

/// `frames` steps of a grSim-like capture: every step one detection packet
/// per camera (frame numbers shared, t_capture 1/60 s apart), geometry every
/// 120 steps; 1 to 3 balls.
inline std::vector<Record> capture_records(int frames, int cameras, int robots_per_team, std::uint32_t seed = 1) {
  std::mt19937 rng(seed);
  std::vector<Record> out;
  const TimeNs t0 = 1'700'000'000'000'000'000;
  for (int f = 0; f < frames; ++f) {
    const TimeS t = f / 60.0;
    for (int c = 0; c < cameras; ++c) {
      SSL_WrapperPacket p = detection_packet(static_cast<std::uint32_t>(c), static_cast<std::uint32_t>(f), t,
                                             robots_per_team, 1 + (f + c) % 3, rng);
      if (f % 120 == 0) p.MergeFrom(geometry_packet(cameras));
      out.push_back({t0 + s_to_ns(t) + 30'000'000 + c * 100'000, 4, p.SerializeAsString()});
    }
  }
  return out;
}

struct ReadResult {
  std::vector<LogRecord> records;
  std::optional<LogProblem> problem;
};

/// Every record of a log, and the problem that ended it (throws like LogReader).
inline ReadResult read_all(const std::string& path) {
  LogReader reader(path);
  ReadResult out;
  LogRecord r;
  while (reader.next(r)) out.records.push_back(r);
  out.problem = reader.problem();
  return out;
}

inline std::string file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// Writes `records` as a log at `path` and returns the file's bytes.
inline std::string log_bytes(const std::string& path, const std::vector<Record>& records,
                             LogWriterOptions options = {}) {
  write_records(path, records, options);
  return file_bytes(path);
}

/// Replaces the file (removed first: truncating a file in place makes ext4
/// flush it, which costs milliseconds per call).
inline void write_file_bytes(const std::string& path, std::string_view bytes) {
  std::filesystem::remove(path);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

}  // namespace vigil::log::samples
