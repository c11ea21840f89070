# programs/step_follow.ctl — follow a user world from a TOML file: a surface with a slope, an end stop
# expect: done
#
# The world is described in programs/worlds/step.toml (segments, arcs and a box); the path is
# relative to this program. The stylus follows the surface at 10 mm/s, pressing 10 N, climbs
# the 30 degree slope with the tracked frame, and stops when it runs into the end stop.
world "worlds/step.toml"

robot {
    compliance 0.32 mm/N
    limit force 60 N
}

frame contact {
    origin at tool
    orientation tracked
}

task follow {
    move compliantly in contact {
        x:  velocity 0 mm/s
        y:  force 10 N
        az: velocity 0 rad/s
    } until y force > 9 N for 0.2 s

    move compliantly in contact {
        x:  velocity 10 mm/s
        y:  force 10 N using PI(kp = 0.75, ki = 8.3 /s)
        az: track on velocity using I(ki = 1 /s)
    } until {
        x force > 5 N for 0.1 s   => done  # the end stop
        y force < 0.5 N for 0.2 s => fail "lost contact"
        time > 120 s              => fail "timeout"
    }
}

run follow
