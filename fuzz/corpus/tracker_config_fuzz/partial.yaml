balls:
  handover_overlap_s: 0.02
ball_filter:
  accel_sigma_m_s2: 0.1
