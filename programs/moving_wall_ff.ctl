# programs/moving_wall_ff.ctl — the moving wall of moving_wall.ctl, with feedforward of its speed
# expect: done
#
# The wall's motion is known, so it is fed forward (paper §3.5, Fig. 5): the frame direction y
# gets wall_speed added to the force law's output, and the steady force error vanishes.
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
        feedforward y wall_speed  # the workpiece's known velocity, task frame
    } until {
        time > 10 s               => done
        y force < 0.5 N for 0.5 s => fail "lost contact"
    }
}

run follow
