world wall { friction = 0.1, gap = 5 mm, velocity = 2 mm/s, disturbance = 3 N, disturbance_at = 1.5 s }
