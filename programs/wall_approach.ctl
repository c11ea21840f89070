# programs/wall_approach.ctl — approach a wall under force control, collide, then step the force
# expect: done
#
# In free space the force law alone sets the speed: K_vx * F_d = 0.32 mm/N * 11 /s * 15 N
# = 52.8 mm/s (paper eq. 15). The collision at that speed overshoots the setpoint by about 20 %
# (paper Fig. 10B), then the setpoint steps from 15 N to 30 N (paper Fig. 10A).
world wall { gap = 40 mm }

robot {
    position_loop omega = 11 rad/s, zeta = 0.75
    compliance 0.32 mm/N
    rate 50 Hz
    limit force 60 N
}

param press = 15 N

frame surface {
    origin at tool
    orientation fixed to tool
}

task approach(f = press) {
    move compliantly in surface {  # free space: only the force law drives the tool
        x:  velocity 0 mm/s
        y:  force f using PI
        az: velocity 0 rad/s
    } until {
        y force > 0.1 N => next  # contact
        time > 5 s      => fail "no wall within reach"
    }

    move compliantly in surface {  # the collision: same law, so no kick at the switch
        x:  velocity 0 mm/s
        y:  force f using PI
        az: velocity 0 rad/s
    } until time > 2 s

    move compliantly in surface {  # a force step of f
        x:  velocity 0 mm/s
        y:  force 2 * f using PI
        az: velocity 0 rad/s
    } until time > 2 s => done
}

run approach
