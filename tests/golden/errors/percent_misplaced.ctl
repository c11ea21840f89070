# a percentage is only for the `speed` of a law (directly or through a param)
world wall
frame f { origin at tool  orientation fixed to world }
move compliantly in f {
    x:  velocity 0 mm/s
    y:  force 50 %
    az: velocity 0 rad/s
} until time > 1 s
