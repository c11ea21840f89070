# programs/moving_wall.ctl — keep pressing a wall that moves away: a steady force error
# expect: done
#
# The wall recedes at wall_speed; the force law can only follow it with an error
# dF = v0 / K_vx = 10 mm/s / 3.52 mm/(s*N) = 2.8 N (paper eq. 16), and loses contact when
# v0 > K_vx * F_d = 35.2 mm/s (eq. 17): try `ctl run programs/moving_wall.ctl -p wall_speed=40mm/s`.
# programs/moving_wall_ff.ctl removes the error with a feedforward of the wall's speed.
# The wall recedes from the start while the robot starts at rest (the PI gives no kick at the
# setpoint step), so close to the limit the first contact takes a second or so: hence `for 2 s`.
param wall_speed = 10 mm/s
param press = 10 N

world wall { gap = 0 mm, velocity = wall_speed }

robot {
    compliance 0.32 mm/N
    limit force 60 N
}

frame surface {
    origin at tool
    orientation fixed to tool
}

task follow(f = press) {
    move compliantly in surface {
        x:  velocity 0 mm/s
        y:  force f using PI
        az: velocity 0 rad/s
    } until {
        time > 10 s             => done
        y force < 0.5 N for 2 s => fail "lost contact"
    }
}

run follow
