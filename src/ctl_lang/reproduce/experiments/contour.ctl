# contour.ctl — two-dimensional contour tracking on the 80 mm arcs workpiece (paper §5.2, Fig. 12)
# with the paper's laws: PI kp 0.75, ki 8.3 /s at 0.32 mm/N for the force, I 1 /s for tracking
param speed = 10 mm/s
param press = 10 N
param length = 1100 mm           # path length to follow
param resolution = 0 mm

world contour

robot {
    position_loop omega = 11 rad/s, zeta = 0.75
    compliance 0.32 mm/N
    rate 50 Hz
    resolution resolution
}

frame contact {
    origin at tool
    orientation tracked
}

task follow {
    move compliantly in contact {
        x:  velocity 0 mm/s
        y:  force press using PI
        az: velocity 0 rad/s
    } until y force > 0.9 * press for 0.2 s

    move compliantly in contact {
        x:  velocity speed
        y:  force press using PI(kp = 0.75, ki = 8.3 /s)
        az: track on velocity using I(ki = 1 /s)
    } until {
        distance > length           => done
        y force < 0.5 N for 0.1 s   => fail "lost contact"
        time > 200 s                => fail "timeout"
    }
}

run follow
