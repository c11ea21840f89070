# the arms are point and ur5e; the servos computed_torque and independent
world wall3d
robot {
    arm ur10
    servo pd
}
frame f { origin at tool  orientation fixed to tool }
move compliantly in f {
    x:  velocity 0 mm/s
    y:  velocity 0 mm/s
    z:  force 5 N
    ax: force 0 N*mm
    ay: force 0 N*mm
    az: velocity 0 rad/s
} until time > 1 s
