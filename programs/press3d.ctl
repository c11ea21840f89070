# expect: done
# Press 20 N on the table of wall3d, hold it for a second, then lift off by 5 mm.
world wall3d { gap = 10 mm }

robot {
    compliance { x: 0.32 mm/N  y: 0.32 mm/N  z: 0.32 mm/N
                 ax: 0.00002 rad/(N*mm)  ay: 0.00002 rad/(N*mm)  az: 0.0001 rad/(N*mm) }
    rate 100 Hz
    limit force 60 N
}

frame tool {
    origin at tool
    orientation fixed to tool
}

task press(f = 20 N) {
    move compliantly in tool {
        x:  velocity 0 mm/s
        y:  velocity 0 mm/s
        z:  force f using PI
        ax: force 0 N*mm
        ay: force 0 N*mm
        az: velocity 0 rad/s
    } until {
        z force > 0.9 * f for 0.2 s => next
        time > 5 s                  => fail "no contact"
    }

    move compliantly in tool {
        x:  velocity 0 mm/s
        y:  velocity 0 mm/s
        z:  force f using PI
        ax: force 0 N*mm
        ay: force 0 N*mm
        az: velocity 0 rad/s
    } until time > 1 s

    move compliantly in tool {
        x:  velocity 0 mm/s
        y:  velocity 0 mm/s
        z:  velocity -10 mm/s
        ax: velocity 0 rad/s
        ay: velocity 0 rad/s
        az: velocity 0 rad/s
    } until z displacement < -5 mm => done
}

run press
