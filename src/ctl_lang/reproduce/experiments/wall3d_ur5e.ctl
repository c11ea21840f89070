# wall3d_ur5e.ctl — press on the table of wall3d on the six-joint arm (arm ur5e; part II §4,
# assumption 3). A force step when the tool starts touching (gap 0), an approach and collision
# when it starts clear of the table. wall3d_point.ctl is the same program on the ideal robot.
param force = 20 N
param gap = 0 mm
param duration = 1.5 s

world wall3d { gap = gap }

robot {
    arm ur5e
    position_loop omega = 11 rad/s, zeta = 0.75
    compliance { x: 0.32 mm/N  y: 0.32 mm/N  z: 0.32 mm/N
                 ax: 0.00002 rad/(N*mm)  ay: 0.00002 rad/(N*mm)  az: 0.0001 rad/(N*mm) }
    rate 100 Hz
    limit force 60 N
}

frame tool {
    origin at tool
    orientation fixed to tool
}

task press {
    move compliantly in tool {
        x:  velocity 0 mm/s
        y:  velocity 0 mm/s
        z:  force force using PI
        ax: force 0 N*mm
        ay: force 0 N*mm
        az: velocity 0 rad/s
    } until time > duration => done
}

run press
