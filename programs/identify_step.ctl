# identify_step.ctl — log a position step for `ctl identify` (part II §5: h(s) from a step)
# expect: done
#
# Rest, then a step of the position setpoint along x (sideways, parallel to the workpiece,
# in free space), then rest while the robot settles:
#   ctl run programs/identify_step.ctl --trace step.csv && ctl identify step.csv
# The language commands velocities, so the step is a velocity pulse of two ticks (the `until`
# sees time 0 and then one period), `step / (2 * period)` each. On another backend give its
# period: `-p period=4ms` for 250 Hz (and `-p step=2mm` for a smaller step).
param step = 10 mm
param period = 20 ms

world wall { gap = 200 mm }  # the wall is far beyond the step

robot {
    rate 1 / period
}

frame tool {
    origin at tool
    orientation fixed to tool
}

task identify_step {
    move compliantly in tool {  # at rest: the trace shows where the robot stands
        x:  velocity 0 mm/s
        y:  velocity 0 mm/s
        az: velocity 0 rad/s
    } until time >= 0.2 s

    move compliantly in tool {  # the step: two ticks of step / (2 * period)
        x:  velocity step / (2 * period)
        y:  velocity 0 mm/s
        az: velocity 0 rad/s
    } until time > 0.5 * period

    move compliantly in tool {  # settle: 2 s is many time constants of an 11 rad/s loop
        x:  velocity 0 mm/s
        y:  velocity 0 mm/s
        az: velocity 0 rad/s
    } until time > 2 s => done
}

run identify_step
