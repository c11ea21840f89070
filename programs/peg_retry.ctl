# programs/peg_retry.ctl — a peg that jams on its first try goes in on the second
# expect: done
#
# The peg starts 2.5 mm beside the hole axis, tilted 3 deg. Pushed straight down it lands
# outside the chamfer, turns over and jams (40 N) about 11 mm down: one try fails. `on fail`
# takes it back to the start height (its start pose, captured by `let`), straightened and
# 1.5 mm nearer the hole; the second try slides in to 43 mm.
world insertion { tilt = 3 deg, offset = 2.5 mm }

robot {
    compliance { x: 0.2 mm/N, y: 0.2 mm/N, az: 0.0001 rad/(N*mm) }
    limit force 80 N
}

frame peg {
    origin at tool
    orientation fixed to tool
}

task push {
    move compliantly in peg {
        x:  force 0 N
        y:  velocity 5 mm/s
        az: force 0 N*mm
    } until {
        y position > 43 mm => done
        y force > 40 N     => fail "jammed"
        time > 20 s        => fail "timeout"
    }
}

let x0 = x position
let y0 = y position

retry 3 times {
    run push
} on fail {
    move to world (x0 - 1.5 mm, y0, 0 deg) at 20 mm/s  # out, straight, nearer the hole
}
