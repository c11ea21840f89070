# tuples of the right length: tilt takes two angles, gap one length, an origin three
# coordinates, fixed-to-world three angles
world insertion3d { tilt = (1 deg, 2 deg, 3 deg), gap = (1 mm, 2 mm), offset = (1 mm, 2 N) }
frame f { origin at world (10 mm, 0 mm)  orientation fixed to world (0 deg, 90 deg) }
move compliantly in f {
    x:  velocity 0 mm/s
    y:  velocity 0 mm/s
    z:  force 5 N
    ax: force 0 N*mm
    ay: force 0 N*mm
    az: velocity 0 rad/s
} until time > 1 s
