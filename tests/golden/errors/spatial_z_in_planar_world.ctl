# a planar world has no z: the error says the world is planar
world contour
frame f { origin at tool  orientation fixed to tool }
move compliantly in f {
    x:  velocity 0 mm/s
    y:  force 10 N
    z:  force 5 N
    az: velocity 0 rad/s
} until time > 1 s
