# programs/touch_retry.ctl — find a wall in short guarded steps, then press and slide
# expect: done
#
# `touch` feels 4 mm ahead with a guarded `move to` and fails when nothing is there; an inner
# `retry` steps 0.5 mm closer between tries, an outer one 1 mm more after three misses. The wall is
# 12 mm away: the first two tries miss, the third touches. A `let` keeps where contact happened,
# and an `if` / `else if` decides what to do: slide along the wall at 6 N when it was where it
# was expected, back off otherwise.
world wall { gap = 12 mm }

robot {
    limit force 60 N
}

frame f {
    origin at tool
    orientation fixed to tool
}

param reach = 4 mm

task touch {
    let y0 = y position

    move to tool (0 mm, reach) at 8 mm/s until {
        y force > 1 N                    => done
        y position > y0 + reach - 0.1 mm => fail "no wall within reach"
    }
}

retry 2 times {
    retry 3 times {
        run touch
    } on fail {
        move to tool (0 mm, 0.5 mm) at 5 mm/s
    }
} on fail {
    move to tool (0 mm, 1 mm) at 5 mm/s
}

let contact = y position

if contact > 11 mm and contact < 13 mm {
    move compliantly in f {
        x:  velocity 3 mm/s
        y:  force 6 N
        az: velocity 0 rad/s
    } until {
        y force > 5 N for 0.5 s and x displacement > 2 mm => done
        time > 5 s                                        => fail "never settled"
    }
} else if contact >= 13 mm {
    move to tool (0 mm, -3 mm) at 5 mm/s
} else {
    move to tool (0 mm, -1 mm) at 5 mm/s
}
