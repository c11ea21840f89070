# static force limit cycles with a position resolution (eq. 21): at most k0 dx
world wall
robot { compliance 0.32 mm/N  resolution 0.02 mm  noise 0.05 N }
frame f { origin at tool  orientation fixed to tool }
move compliantly in f {
    x: velocity 0 mm/s
    y: force 10 N
    az: velocity 0 rad/s
} until time > 2 s => done
