# spatial constructs: tuple world parameters, arm and servo, six compliances with a centre,
# a three-coordinate origin and three fixed-axis angles
world insertion3d { tilt = (2 deg, -1.5 deg), offset = (0.5 mm, -0.5 mm) }

robot {
    arm ur5e
    servo independent
    compliance { x: 0.32 mm/N  y: 0.32 mm/N  z: 0.32 mm/N
                 ax: 0.00002 rad/(N*mm)  ay: 0.00002 rad/(N*mm)  az: 0.0001 rad/(N*mm)
                 centre at (0 mm, 0 mm, -60 mm) }
}

frame bench {
    origin at world (100 mm, 0 mm, -20 mm)
    orientation fixed to world (0 deg, 0 deg, 90 deg)
}

move compliantly in bench {
    x:  velocity 0 mm/s
    y:  velocity 0 mm/s
    z:  force 10 N
    ax: force 0 N*mm
    ay: force 0 N*mm
    az: velocity 0 rad/s
} until z force > 9 N
