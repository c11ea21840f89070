# the centre takes three lengths
world wall3d
robot {
    compliance { x: 0.32 mm/N  y: 0.32 mm/N  z: 0.32 mm/N
                 ax: 0.00002 rad/(N*mm)  ay: 0.00002 rad/(N*mm)  az: 0.0001 rad/(N*mm)
                 centre at (0, 0 mm, -60 N) }
}
frame f { origin at tool  orientation fixed to tool }
move compliantly in f {
    x:  velocity 0 mm/s
    y:  velocity 0 mm/s
    z:  force 5 N
    ax: force 0 N*mm
    ay: force 0 N*mm
    az: velocity 0 rad/s
} until time > 1 s
