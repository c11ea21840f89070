# insertion.ctl — planar peg-in-hole, 30 mm peg, 0.1 mm clearance (paper §5.3), from a start
# pose with an orientation error `tilt` and a lateral error `offset`
param tilt = 2 deg
param offset = 1 mm
param depth = 40 mm
param mouth = 5 mm               # where the world puts the hole's mouth: y = 5 mm, the peg's
                                 # lowest corner starting at y = 0

world insertion { tilt = tilt, offset = offset, depth = depth }

robot {
    compliance { x: 0.2 mm/N  y: 0.2 mm/N  az: 0.0001 rad/(N*mm) }
    limit force 80 N
}

frame peg {
    origin at tool
    orientation fixed to tool
}

task insert {
    move compliantly in peg {
        x:  force 0 N
        y:  force 10 N
        az: force 0 N*mm
    } until y force > 8 N for 0.1 s

    move compliantly in peg {
        x:  force 0 N
        y:  velocity 5 mm/s
        az: force 0 N*mm
    } until {
        y position > mouth + depth - 2 mm => done     # the peg tip 38 mm deep
        y force > 40 N                    => fail "jammed"
        time > 20 s                       => fail "timeout"
    }
}

run insert
