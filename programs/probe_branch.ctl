# programs/probe_branch.ctl — find the wall, then decide by where it was
# expect: done
#
# The task approaches under force control with its speed capped at 20 mm/s (K_vx·F_d would be
# 35 mm/s), remembers where contact happened (`let`) and branches on it: a wall nearer than
# `near` is followed sideways at 10 N; a farther one is only touched, and the tool backs off
# 5 mm. With the default gap the wall is near; `ctl run -p gap=15mm` takes the other branch.
param gap = 6 mm

world wall { gap = gap }

robot {
    compliance 0.32 mm/N
    limit force 60 N
}

frame surface {
    origin at tool
    orientation fixed to tool
}

task probe(near = 10 mm) {
    move compliantly in surface {
        x:  velocity 0 mm/s
        y:  force 10 N using PI limit 20 mm/s
        az: velocity 0 rad/s
    } until {
        y force > 1 N for 0.1 s => next
        time > 5 s              => fail "no wall"
    }

    let contact = y position

    if contact < near {
        move compliantly in surface {
            x:  velocity 10 mm/s
            y:  force 10 N using PI
            az: velocity 0 rad/s
        } until distance > 20 mm => done
    } else {
        move to tool (0 mm, -5 mm) at 20 mm/s
    }
}

run probe
