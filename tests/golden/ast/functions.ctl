move compliantly in f {
    x: velocity ramp(0 mm/s, 10 mm/s, 2 s)
    y: force min(5 N, max(2 N, abs(-3 N)))
    az: velocity 0.1 rad/s * sin(30 deg) + 0.1 rad/s * cos(0.5)
} until time > 1 s
