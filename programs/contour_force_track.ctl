# programs/contour_force_track.ctl — the contour of contour.ctl, tracked on the contact force
# expect: done
#
# The frame's rotation is estimated from the direction of the measured force,
# theta = atan2(-f_x, f_y) (the force is normal to a frictionless edge), instead of from the
# direction of motion. With friction the estimate is biased by atan(friction): try
# `world contour { friction = 0.1 }` and watch the final angle.
world contour

robot {
    position_loop omega = 11 rad/s, zeta = 0.75
    compliance 0.32 mm/N
    rate 50 Hz
    limit force 60 N
}

param speed = 10 mm/s
param press = 10 N

frame contact {
    origin at tool
    orientation tracked
}

task follow(v = speed, f = press) {
    move compliantly in contact {
        x:  velocity 0 mm/s
        y:  force f using PI
        az: velocity 0 rad/s
    } until y force > 0.9 * f for 0.2 s

    move compliantly in contact {
        x:  velocity v
        y:  force f using PI(kp = 0.75, ki = 8.3 /s)
        az: track on force using I(ki = 1 /s)
    } until {
        distance > 1100 mm        => done
        y force < 0.5 N for 0.1 s => fail "lost contact"
        time > 200 s              => fail "timeout"
    }
}

run follow
