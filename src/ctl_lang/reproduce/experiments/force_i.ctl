# force_i.ctl — a force step with the designed integral law (paper §2.1, eq. 8-10, §5.1)
param force = 15 N
param stiffness = 3 N/mm
param gap = 0 mm
param duration = 2 s

world wall { gap = gap }

robot {
    position_loop omega = 11 rad/s, zeta = 0.75
    compliance 1 / stiffness
    rate 50 Hz
}

frame tool {
    origin at tool
    orientation fixed to tool
}

task press {
    move compliantly in tool {
        x:  velocity 0 mm/s
        y:  force force using I
        az: velocity 0 rad/s
    } until time > duration => done
}

run press
