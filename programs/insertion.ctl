# programs/insertion.ctl — planar peg-in-hole: comply sideways and in rotation, push down
world insertion { tilt = 2 deg, offset = 1 mm }

robot {
    compliance { x: 0.2 mm/N  y: 0.2 mm/N  az: 0.0001 rad/(N*mm) }
    limit force 80 N
}

frame peg {
    origin at tool
    orientation fixed to tool
}

task insert {
    move compliantly in peg {          # approach under force control: speed limited by design
        x:  force 0 N
        y:  force 10 N
        az: force 0 N*mm
    } until {
        y force > 8 N for 0.1 s  => next   # landed on the chamfer or the edge
        y position > 6 mm        => next   # or slid straight into the mouth (gap 5 mm)
    }

    move compliantly in peg {
        x:  force 0 N
        y:  velocity 5 mm/s
        az: force 0 N*mm
    } until {
        y position > 43 mm       => done   # 38 mm below the mouth
        y force > 40 N           => fail "jammed"
        time > 20 s              => fail "timeout"
    }
}

run insert
