robot {
    position_loop omega = 11 Hz, zeta = 0.75 s, gamma = 1
    compliance 0.0001 rad/(N*mm)
    limit force 60 N*mm
    limit torque 10 N
    resolution -1 mm
    noise 0.1 mm
}
