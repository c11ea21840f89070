world contour
param press = 10 mm/s
frame contact { origin at tool  orientation tracked }
task follow(f = press) {
    move compliantly in contakt {
        x: velocity 10 N
        y: force f using PID
    } until y force > 5
}
run follow(g = 2)
