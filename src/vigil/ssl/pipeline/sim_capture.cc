#include "vigil/ssl/pipeline/sim_capture.h"

#include "ssl_vision_wrapper.pb.h"
#include "vigil/ssl/sources/log/log_writer.h"
#include "vigil/ssl/sources/vision/vision_convert.h"

namespace vigil {

SimCaptureSummary write_sim_capture(const sim::SimOutput& s, const std::string& log_path,
                                    const std::string& truth_prefix) {
  SimCaptureSummary summary;
  log::LogWriter writer(log_path);
  SSL_WrapperPacket geometry_packet;
  ssl::to_geometry_data(s.geometry, *geometry_packet.mutable_geometry());
  const std::string geometry_bytes = geometry_packet.SerializeAsString();
  SSL_WrapperPacket packet;
  std::string bytes;
  double next_geometry_s = -1e300;
  for (const sim::SimPacket& p : s.packets) {
    if (p.frame.t_capture_s >= next_geometry_s) {  // SSL-Vision sends geometry about every 3 s
      writer.write(p.receive_time_ns, log::MessageType::kVision2014, geometry_bytes);
      next_geometry_s = p.frame.t_capture_s + 3.0;
      ++summary.geometry_packets;
    }
    packet.Clear();
    ssl::to_detection_frame(p.frame, *packet.mutable_detection());
    packet.SerializeToString(&bytes);
    writer.write(p.receive_time_ns, log::MessageType::kVision2014, bytes);
    ++summary.detection_packets;
  }
  writer.close();
  write_ground_truth(s.truth, truth_prefix + ".sim_ball.csv", truth_prefix + ".sim_robots.csv");
  return summary;
}

}  // namespace vigil
