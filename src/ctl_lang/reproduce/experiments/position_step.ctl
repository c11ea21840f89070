# position_step.ctl — step response of the identified position loop (paper §5, Fig. 9)
# The language commands velocities, so the step of the position setpoint is a short velocity
# pulse (the `until` sees time 0 and then one period: two ticks); the analysis counts time from
# the middle of the setpoint ramp the robot received.
param step = 10 mm
param period = 20 ms

world wall { gap = 200 mm }      # free space: the wall is far beyond the step

robot {
    position_loop omega = 11 rad/s, zeta = 0.75
    compliance 0.32 mm/N
    rate 1 / period
}

frame tool {
    origin at tool
    orientation fixed to tool
}

task position_step {
    move compliantly in tool {
        x:  velocity 0 mm/s
        y:  velocity step / (2 * period)
        az: velocity 0 rad/s
    } until time > 0.5 * period

    move compliantly in tool {
        x:  velocity 0 mm/s
        y:  velocity 0 mm/s
        az: velocity 0 rad/s
    } until time > 1.5 s => done
}

run position_step
