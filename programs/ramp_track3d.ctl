# expect: done
# A user MJCF world (worlds/ramp.xml, a plate turned 8 deg about x): touch it pressing 5 N along
# z, then slide 60 mm along y while `ax` tracks the slope from `y` in velocity and `z` in force;
# the frame and the tool turn to the ramp's 8 deg and the press stays 5 N.
world "worlds/ramp.xml"

robot {
    compliance { x: 0.32 mm/N  y: 0.32 mm/N  z: 0.32 mm/N
                 ax: 0.00002 rad/(N*mm)  ay: 0.00002 rad/(N*mm)  az: 0.0001 rad/(N*mm) }
    rate 100 Hz
    limit force 60 N
}

frame slide {
    origin at tool
    orientation tracked
}

task go {
    move compliantly in slide {
        x:  velocity 0 mm/s
        y:  velocity 0 mm/s
        z:  force 5 N using PI
        ax: velocity 0 rad/s
        ay: force 0 N*mm
        az: velocity 0 rad/s
    } until {
        z force > 4.5 N for 0.2 s => next
        time > 3 s                => fail "no ramp"
    }

    move compliantly in slide {
        x:  velocity 0 mm/s
        y:  velocity 10 mm/s
        z:  force 5 N using PI
        ax: track on velocity using I(ki = 2 /s)
        ay: force 0 N*mm
        az: velocity 0 rad/s
    } until {
        y displacement > 60 mm    => done
        z force < 0.5 N for 0.1 s => fail "lost the ramp"
        time > 10 s               => fail "timeout"
    }
}

run go
