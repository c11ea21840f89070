# a tracking direction on force with a PI tracking law, next to a tracker on velocity
world contour
frame c { origin at tool  orientation tracked }
move compliantly in c {
    x: velocity 5 mm/s
    y: force 8 N
    az: track on force using PI(kp = 0.2, ki = 2 /s)
} until distance > 100 mm => done
move compliantly in c {
    x: velocity 5 mm/s
    y: force 8 N
    az: track on velocity
} until distance > 100 mm => done
