# az tracks from x and y, one in velocity and one in force; here both are velocities
world contour3d
frame f { origin at tool  orientation tracked }
move compliantly in f {
    x:  velocity 10 mm/s
    y:  velocity 0 mm/s
    z:  force 5 N
    ax: force 0 N*mm
    ay: force 0 N*mm
    az: track on velocity
} until time > 1 s
