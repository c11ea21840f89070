# approach under force control (eq. 15): 15 N against k0 = 3 N/mm with the designed PI -> 55 mm/s
world wall { gap = 20 mm }
robot { compliance 1 mm / 3 N  limit velocity 200 mm/s }
frame f { origin at tool  orientation fixed to tool }
move compliantly in f {
    x: velocity 0 mm/s
    y: force 15 N
    az: velocity 0 rad/s
} until y force > 13.5 N for 0.2 s => done
