# a misspelled measurement in an until condition
world wall
frame f { origin at tool  orientation fixed to world }
move compliantly in f {
    x:  velocity 0 mm/s
    y:  force 10 N
    az: velocity 0 rad/s
} until y forse > 9 N for 0.2 s
