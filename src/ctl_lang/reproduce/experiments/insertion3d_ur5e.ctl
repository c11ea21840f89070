# insertion3d_ur5e.ctl — spatial peg-in-hole (paper §5.3 in six directions) on the
# six-joint arm (arm ur5e): a 30 mm square peg, 0.1 mm clearance, from a start pose tilted by
# (tilt_x, tilt_y) and offset by (offset_x, offset_y) from the hole's axis. It lands on the
# chamfer, then pushes in at 5 mm/s while it complies sideways and in tilt.
# insertion3d_point.ctl is the same program on the ideal robot.
param tilt_x = 0 deg
param tilt_y = 0 deg
param offset_x = 0 mm
param offset_y = 0 mm

world insertion3d { tilt = (tilt_x, tilt_y), offset = (offset_x, offset_y) }

robot {
    arm ur5e
    compliance { x: 0.2 mm/N  y: 0.2 mm/N  z: 0.2 mm/N
                 ax: 0.0001 rad/(N*mm)  ay: 0.0001 rad/(N*mm)  az: 0.0001 rad/(N*mm) }
    rate 100 Hz
    limit force 80 N
}

frame peg {
    origin at tool
    orientation fixed to tool
}

task insert {
    move compliantly in peg {
        x:  force 0 N
        y:  force 0 N
        z:  force 10 N
        ax: force 0 N*mm
        ay: force 0 N*mm
        az: velocity 0 rad/s
    } until {
        z force > 8 N for 0.1 s => next  # landed on the chamfer or the edge
        z position > 6 mm       => next  # or slid straight into the mouth (gap 5 mm)
    }

    move compliantly in peg {
        x:  force 0 N
        y:  force 0 N
        z:  velocity 5 mm/s
        ax: force 0 N*mm
        ay: force 0 N*mm
        az: velocity 0 rad/s
    } until {
        z position > 43 mm => done  # 38 mm below the mouth
        z force > 40 N     => fail "jammed"
        time > 20 s        => fail "timeout"
    }
}

run insert
