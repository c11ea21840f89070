# contour force error on the 80 mm arcs (eq. 25) at 20 mm/s, and above the arc contact-loss speed
world contour
robot { compliance 0.32 mm/N }
frame c { origin at tool  orientation tracked }
param press = 10 N
task follow(v) {
    move compliantly in c {
        x: velocity v
        y: force press using PI(kp = 0.75, ki = 8.3 /s)
        az: track on velocity using I(ki = 1 /s)
    } until distance > 1100 mm => done
}
run follow(20 mm/s)
run follow(v = 60 mm/s)
