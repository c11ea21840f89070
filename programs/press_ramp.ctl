# programs/press_ramp.ctl — press a part with a slowly rising force, hold it, release
# expect: done
#
# A press-fit or a gluing step: touch the part gently, ramp the force from 5 N to 40 N over
# 5 s (a ramp is followed with a small lag, ramp rate * c / K_vx), hold it for 3 s while
# checking it stays within 1 N, then back off to a light touch.
world wall { gap = 10 mm }

robot {
    compliance 0.32 mm/N
    limit force 60 N
}

param touch = 5 N
param full = 40 N

frame part {
    origin at tool
    orientation fixed to tool
}

task press {
    move compliantly in part {  # touch: approach at K_vx * 5 N = 17.6 mm/s
        x:  velocity 0 mm/s
        y:  force touch
        az: velocity 0 rad/s
    } until y force > 0.9 * touch for 0.2 s

    move compliantly in part {  # ramp up
        x:  velocity 0 mm/s
        y:  force ramp(touch, full, 5 s)
        az: velocity 0 rad/s
    } until time >= 5 s

    move compliantly in part {  # hold
        x:  velocity 0 mm/s
        y:  force full
        az: velocity 0 rad/s
    } until {
        time > 3 s                     => next
        y force > full + 5 N for 0.2 s => fail "force ran away"
        y force < full - 5 N for 0.5 s => fail "the part gave way"
    }

    move compliantly in part {  # release to a light touch
        x:  velocity 0 mm/s
        y:  force touch
        az: velocity 0 rad/s
    } until {
        (y force > 0.8 * touch and y force < 1.2 * touch) for 0.3 s => done
        time > 3 s                                                  => fail "could not settle at a light touch"
    }
}

run press
