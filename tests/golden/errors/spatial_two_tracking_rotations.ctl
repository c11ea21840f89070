# one tracking rotation per move
world contour3d
frame f { origin at tool  orientation tracked }
move compliantly in f {
    x:  velocity 10 mm/s
    y:  force 10 N
    z:  force 5 N
    ax: track on force
    ay: force 0 N*mm
    az: track on velocity
} until time > 1 s
