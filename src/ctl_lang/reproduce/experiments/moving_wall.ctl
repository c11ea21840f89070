# moving_wall.ctl — keep pressing on a wall that moves away at v0 (paper §3.2, eq. 16-17) and,
# with `ff` set to v0, the same with the known motion fed forward (§3.5, Fig. 5)
param force = 15 N
param stiffness = 3 N/mm
param v0 = 20 mm/s               # workpiece velocity, away from the tool
param ff = 0 mm/s                # feedforward velocity along y
param duration = 4 s

world wall { gap = 0 mm, velocity = v0 }

robot {
    position_loop omega = 11 rad/s, zeta = 0.75
    compliance 1 / stiffness
    rate 50 Hz
}

frame tool {
    origin at tool
    orientation fixed to tool
}

task follow {
    move compliantly in tool {
        x:  velocity 0 mm/s
        y:  force force using PI
        az: velocity 0 rad/s
        feedforward y ff
    } until time > duration => done
}

run follow
