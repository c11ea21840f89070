# expect: done
# Spatial peg-in-hole: a 30 mm round peg, tilted 2° about x and -1.5° about y and 0.5 mm off the
# hole axis, lands on the chamfer, then pushes in at 5 mm/s while it complies sideways and in tilt.
world insertion3d { tilt = (2 deg, -1.5 deg), offset = (0.5 mm, -0.5 mm) }

robot {
    compliance { x: 0.2 mm/N  y: 0.2 mm/N  z: 0.2 mm/N
                 ax: 0.0001 rad/(N*mm)  ay: 0.0001 rad/(N*mm)  az: 0.0001 rad/(N*mm) }
    rate 100 Hz
    limit force 80 N
}

frame peg {
    origin at tool
    orientation fixed to tool
}

task insert {
    move compliantly in peg {
        x:  force 0 N
        y:  force 0 N
        z:  force 10 N
        ax: force 0 N*mm
        ay: force 0 N*mm
        az: velocity 0 rad/s
    } until {
        z force > 8 N for 0.1 s => next  # landed on the chamfer or the edge
        z position > 6 mm       => next  # or slid straight into the mouth (gap 5 mm)
    }

    move compliantly in peg {
        x:  force 0 N
        y:  force 0 N
        z:  velocity 5 mm/s
        ax: force 0 N*mm
        ay: force 0 N*mm
        az: velocity 0 rad/s
    } until {
        z position > 43 mm => done  # 38 mm below the mouth
        z force > 40 N     => fail "jammed"
        time > 20 s        => fail "timeout"
    }
}

run insert
