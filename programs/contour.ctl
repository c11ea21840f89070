# programs/contour.ctl — follow the edge of the contour workpiece at 10 mm/s, pressing 10 N
world contour

robot {
    position_loop omega = 11 rad/s, zeta = 0.75   # identified closed position loop h(s)
    compliance 0.32 mm/N                           # passive compliance k0^-1 (all translations)
    rate 50 Hz                                     # control rate of the external loops
    limit force 60 N                               # supervision: exceeded -> safe stop
}

param speed = 10 mm/s
param press = 10 N

frame contact {
    origin at tool                # task-frame origin rides on the tool tip
    orientation tracked           # rotated by the tracking direction below
}

task follow(v = speed, f = press) {
    move compliantly in contact {       # approach: speed set by the force law (K_vx * f)
        x:  velocity 0 mm/s
        y:  force f using PI
        az: velocity 0 rad/s
    } until y force > 0.9 * f for 0.2 s

    move compliantly in contact {
        x:  velocity v
        y:  force f using PI(kp = 0.75, ki = 8.3 /s)
        az: track on velocity using I(ki = 1 /s)
    } until {
        distance > 1100 mm          => done
        y force < 0.5 N for 0.1 s   => fail "lost contact"
        time > 200 s                => fail "timeout"
    }
}

run follow
