#include "vigil/ssl/sinks/tracked_frame_encoder.h"

#include <fmt/format.h>

#include <random>

namespace vigil {

std::string make_uuid() {
  std::random_device rd;
  std::uniform_int_distribution<std::uint32_t> byte(0, 255);
  unsigned char b[16];
  for (auto& x : b) x = static_cast<unsigned char>(byte(rd));
  b[6] = (b[6] & 0x0f) | 0x40;  // version 4
  b[8] = (b[8] & 0x3f) | 0x80;  // RFC 4122 variant
  return fmt::format("{:02x}{:02x}{:02x}{:02x}-{:02x}{:02x}-{:02x}{:02x}-{:02x}{:02x}-{:02x}{:02x}{:02x}{:02x}{:02x}{:02x}",
                     b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7], b[8], b[9], b[10], b[11], b[12], b[13], b[14], b[15]);
}

void encode_tracked_frame(const WorldState& world, std::uint32_t frame_number, const TrackedFrameSource& source,
                          vigil::tracked::TrackerWrapperPacket& out) {
  namespace tr = vigil::tracked;
  out.Clear();
  out.set_uuid(source.uuid);
  out.set_source_name(source.source_name);
  tr::TrackedFrame* f = out.mutable_tracked_frame();
  f->set_frame_number(frame_number);
  f->set_timestamp(world.t_s);
  for (const BallEstimate& b : world.balls) {
    tr::TrackedBall* tb = f->add_balls();
    tb->mutable_pos()->set_x(static_cast<float>(b.p_F_m.x()));
    tb->mutable_pos()->set_y(static_cast<float>(b.p_F_m.y()));
    tb->mutable_pos()->set_z(static_cast<float>(b.p_F_m.z()));
    tb->mutable_vel()->set_x(static_cast<float>(b.v_F_m_s.x()));
    tb->mutable_vel()->set_y(static_cast<float>(b.v_F_m_s.y()));
    tb->mutable_vel()->set_z(static_cast<float>(b.v_F_m_s.z()));
    tb->set_visibility(static_cast<float>(b.visibility));
  }
  for (const RobotEstimate& r : world.robots) {
    tr::TrackedRobot* t = f->add_robots();
    t->mutable_robot_id()->set_id(static_cast<std::uint32_t>(r.id));
    t->mutable_robot_id()->set_team(r.team == Team::kYellow ? tr::YELLOW : tr::BLUE);
    t->mutable_pos()->set_x(static_cast<float>(r.p_F_m.x()));
    t->mutable_pos()->set_y(static_cast<float>(r.p_F_m.y()));
    t->set_orientation(static_cast<float>(r.orientation_rad));
    t->mutable_vel()->set_x(static_cast<float>(r.v_F_m_s.x()));
    t->mutable_vel()->set_y(static_cast<float>(r.v_F_m_s.y()));
    t->set_vel_angular(static_cast<float>(r.omega_rad_s));
    t->set_visibility(static_cast<float>(r.visibility));
  }
  if (world.kick) {
    const KickEvent& k = *world.kick;
    tr::KickedBall* kb = f->mutable_kicked_ball();
    kb->mutable_pos()->set_x(static_cast<float>(k.p_F_m.x()));
    kb->mutable_pos()->set_y(static_cast<float>(k.p_F_m.y()));
    kb->mutable_vel()->set_x(static_cast<float>(k.v_F_m_s.x()));
    kb->mutable_vel()->set_y(static_cast<float>(k.v_F_m_s.y()));
    kb->mutable_vel()->set_z(static_cast<float>(k.vz_m_s));  // > 0: a chip (ssl/world/chip_stage.h)
    kb->set_start_timestamp(k.t_start_s);
    kb->set_stop_timestamp(k.t_stop_s);
    kb->mutable_stop_pos()->set_x(static_cast<float>(k.p_stop_F_m.x()));
    kb->mutable_stop_pos()->set_y(static_cast<float>(k.p_stop_F_m.y()));
    if (k.kicker) {
      kb->mutable_robot_id()->set_id(static_cast<std::uint32_t>(k.kicker->second));
      kb->mutable_robot_id()->set_team(k.kicker->first == Team::kYellow ? tr::YELLOW : tr::BLUE);
    }
  }
  f->add_capabilities(tr::CAPABILITY_DETECT_FLYING_BALLS);  // chips followed in 3D
  f->add_capabilities(tr::CAPABILITY_DETECT_MULTIPLE_BALLS);
  f->add_capabilities(tr::CAPABILITY_DETECT_KICKED_BALLS);
}

}  // namespace vigil
