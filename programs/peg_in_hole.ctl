# programs/peg_in_hole.ctl — planar peg-in-hole to full depth, for any start tilt up to 3 degrees
# expect: done
#
# The controller of insertion.ctl (comply in x and in rotation, push along y), with end
# conditions that measure the depth from the tool's start rather than from where the approach
# stopped: the approach ends at the first firm contact or once the tip is in the mouth of the
# hole (the mouth is 5 mm ahead of the start), and the insertion ends 38 mm below the mouth.
world insertion { tilt = 3 deg, offset = 1 mm }

robot {
    compliance { x: 0.2 mm/N, y: 0.2 mm/N, az: 0.0001 rad/(N*mm) }
    limit force 80 N
}

frame peg {
    origin at tool
    orientation fixed to tool
}

task insert {
    move compliantly in peg {  # approach under force control in every direction
        x:  force 0 N
        y:  force 10 N
        az: force 0 N*mm
    } until {
        y force > 8 N for 0.1 s => next  # landed on the chamfer or the edge
        y position > 6 mm       => next  # or slipped straight into the mouth
    }

    move compliantly in peg {  # insert: velocity along the hole, comply sideways
        x:  force 0 N
        y:  velocity 5 mm/s
        az: force 0 N*mm
    } until {
        y position > 43 mm => done  # 38 mm below the mouth
        y force > 40 N     => fail "jammed"
        time > 20 s        => fail "timeout"
    }
}

run insert
