robot {
    position_loop omega = 11 rad/s, zeta = 0.75
}
