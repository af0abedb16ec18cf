#include "vigil/ssl/sources/tracked/tracked_frame_decoder.h"

#include "ssl_tracked.pb.h"

#include <cmath>

namespace vigil {

namespace {

bool finite(double x) { return std::isfinite(x); }

}  // namespace

bool decode_tracked_frame(std::string_view bytes, DecodedTrackedFrame& out, TrackedFrameCounters& c) {
  ++c.packets;
  vigil::tracked::TrackerWrapperPacket p;
  if (!p.ParseFromArray(bytes.data(), static_cast<int>(bytes.size())) || !p.has_tracked_frame() ||
      !finite(p.tracked_frame().timestamp())) {
    ++c.undecodable;
    return false;
  }
  const auto& f = p.tracked_frame();
  out.uuid = p.uuid();
  out.source_name = p.source_name();
  out.frame_number = f.frame_number();
  WorldState& w = out.world;
  w = WorldState{};
  w.t_s = f.timestamp();
  for (const auto& b : f.balls()) {
    BallEstimate e;
    e.p_F_m = {b.pos().x(), b.pos().y(), b.pos().z()};
    if (b.has_vel()) e.v_F_m_s = {b.vel().x(), b.vel().y(), b.vel().z()};
    e.visibility = b.has_visibility() ? b.visibility() : 1.0;
    e.score = 1.0;
    e.track_id = static_cast<std::uint32_t>(w.balls.size() + 1);
    if (!e.p_F_m.allFinite() || !e.v_F_m_s.allFinite() || !finite(e.visibility)) {
      ++c.dropped;
      continue;
    }
    w.balls.push_back(e);
  }
  for (const auto& r : f.robots()) {
    const auto team = r.robot_id().team();
    if (!r.robot_id().has_id() || (team != vigil::tracked::YELLOW && team != vigil::tracked::BLUE)) {
      ++c.dropped;
      continue;
    }
    RobotEstimate e;
    e.team = team == vigil::tracked::YELLOW ? Team::kYellow : Team::kBlue;
    e.id = static_cast<int>(r.robot_id().id());
    e.p_F_m = {r.pos().x(), r.pos().y()};
    e.orientation_rad = r.orientation();
    if (r.has_vel()) e.v_F_m_s = {r.vel().x(), r.vel().y()};
    e.omega_rad_s = r.vel_angular();
    e.visibility = r.has_visibility() ? r.visibility() : 1.0;
    if (!e.p_F_m.allFinite() || !e.v_F_m_s.allFinite() || !finite(e.orientation_rad) || !finite(e.omega_rad_s)) {
      ++c.dropped;
      continue;
    }
    w.robots.push_back(e);
  }
  if (f.has_kicked_ball()) {
    const auto& k = f.kicked_ball();
    KickEvent e;
    e.p_F_m = {k.pos().x(), k.pos().y()};
    e.v_F_m_s = {k.vel().x(), k.vel().y()};
    e.vz_m_s = k.vel().z();
    e.chip = e.vz_m_s > 0.0;
    e.t_start_s = k.start_timestamp();
    e.t_stop_s = k.has_stop_timestamp() ? k.stop_timestamp() : k.start_timestamp();
    if (k.has_stop_pos()) e.p_stop_F_m = {k.stop_pos().x(), k.stop_pos().y()};
    if (e.p_F_m.allFinite() && e.v_F_m_s.allFinite() && e.p_stop_F_m.allFinite() && finite(e.t_start_s) &&
        finite(e.t_stop_s))
      w.kick = e;
    else
      ++c.dropped;
  }
  return true;
}

}  // namespace vigil
