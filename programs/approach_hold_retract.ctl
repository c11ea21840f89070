# programs/approach_hold_retract.ctl — a guarded approach, a force hold, a retract to the start
# expect: done
#
# `move to` drives the tool towards a pose 30 mm beyond the wall (20 mm away) and is guarded:
# it stops as soon as the wall pushes back with 1 N. Then the force law holds 10 N for 1 s, and
# a second `move to` takes the tool back to where it started (captured by `let`), ending on
# that pose within the robot's resolution.
world wall { gap = 20 mm }

robot {
    compliance 0.32 mm/N
    rate 50 Hz
    limit force 60 N
}

frame surface {
    origin at tool
    orientation fixed to tool
}

let home_x = x position
let home_y = y position

move to tool (0 mm, 30 mm) at 10 mm/s until {
    y force > 1 N => next
    time > 5 s    => fail "no wall within 30 mm"
}

move compliantly in surface {
    x:  velocity 0 mm/s
    y:  force 10 N using PI
    az: velocity 0 rad/s
} until time > 1 s

move to world (home_x, home_y, 0 deg) at 20 mm/s
