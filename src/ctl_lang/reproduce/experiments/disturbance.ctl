# disturbance.ctl — a step force disturbance in the actuation while pressing (paper §3.3.2,
# eq. 19): the force loop must bring the contact force back to its setpoint
param force = 15 N
param stiffness = 3 N/mm
param disturbance = 50 N
param disturbance_at = 1.5 s
param duration = 4 s

world wall { gap = 0 mm, disturbance = disturbance, disturbance_at = disturbance_at }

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
        y:  force force using PI
        az: velocity 0 rad/s
    } until time > duration => done
}

run press
