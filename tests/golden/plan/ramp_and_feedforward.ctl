# a time-varying setpoint (ramp), feedforward of known workpiece motion, a motion constraint
world wall { velocity = 5 mm/s }
robot { compliance 0.32 mm/N }
param top = 20 N
frame f {
    origin at tool
    orientation fixed to world 0 deg
    feedforward y 5 mm/s in world
}
move compliantly in f {
    x: velocity ramp(0 mm/s, 10 mm/s, 2 s)
    y: force ramp(2 N, top, 1 s)
    az: velocity 0 rad/s
    constrain tool orientation fixed to world
} until {
    x displacement > 50 mm => done
    time > 10 s or y force > 1.5 * top => fail "timeout or overload"
}
