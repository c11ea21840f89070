# force_pi.ctl — PI force control against the wall (paper §5.1, Fig. 10): a force step when the
# tool starts touching (gap 0), an approach and collision when it starts clear of the wall.
# Three tasks: the designed PI (eq. 13) and the same with its gains scaled to 71 % and 50 %.
# `resolution` quantises the position measurement (limit cycles, §3.6).
param force = 15 N
param stiffness = 3 N/mm          # contact stiffness k0 of the paper's test
param gap = 0 mm
param resolution = 0 mm
param duration = 2 s

world wall { gap = gap }

robot {
    position_loop omega = 11 rad/s, zeta = 0.75
    compliance 1 / stiffness
    rate 50 Hz
    resolution resolution
}

frame tool {
    origin at tool
    orientation fixed to tool
}

task pi_100 {
    move compliantly in tool {
        x:  velocity 0 mm/s
        y:  force force using PI
        az: velocity 0 rad/s
    } until time > duration => done
}

task pi_71 {
    move compliantly in tool {
        x:  velocity 0 mm/s
        y:  force force using PI(speed = 71 %)
        az: velocity 0 rad/s
    } until time > duration => done
}

task pi_50 {
    move compliantly in tool {
        x:  velocity 0 mm/s
        y:  force force using PI(speed = 50 %)
        az: velocity 0 rad/s
    } until time > duration => done
}

run pi_100
