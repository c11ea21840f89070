# contour3d_point.ctl — follow the S-edge of contour3d (paper §5.2, Fig. 12, in six directions)
# with the ideal robot (arm point): 10 N against the edge, 5 N down on the table, the frame
# tracked about z. `length` ends the run early (--quick stops at the end of the concave arc).
# contour3d_ur5e.ctl is the same program on the six-joint arm.
param speed = 10 mm/s
param length = 1100 mm

world contour3d

robot {
    arm point
    position_loop omega = 11 rad/s, zeta = 0.75
    compliance { x: 0.32 mm/N  y: 0.32 mm/N  z: 0.32 mm/N
                 ax: 0.00002 rad/(N*mm)  ay: 0.00002 rad/(N*mm)  az: 0.0001 rad/(N*mm) }
    rate 100 Hz
    limit force 60 N
}

frame contact {
    origin at tool
    orientation tracked
}

task follow {
    move compliantly in contact {
        x:  velocity 0 mm/s
        y:  force 10 N using PI
        z:  force 5 N using PI
        ax: force 0 N*mm
        ay: force 0 N*mm
        az: velocity 0 rad/s
    } until y force > 9 N for 0.2 s

    move compliantly in contact {
        x:  velocity speed
        y:  force 10 N using PI(kp = 0.75, ki = 8.3 /s)
        z:  force 5 N using PI
        ax: force 0 N*mm
        ay: force 0 N*mm
        az: track on velocity using I(ki = 1 /s)
    } until {
        distance > length           => done
        y force < 0.5 N for 0.1 s   => fail "lost contact"
        time > 200 s                => fail "timeout"
    }
}

run follow
