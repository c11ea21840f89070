# the paper's three PI controllers of Fig. 10: designed, 71 % and 50 % of the designed gains
world wall
robot { compliance 0.3333 mm/N }
frame f { origin at tool  orientation fixed to tool }
task approach(f = 15 N) {
    move compliantly in f {
        x: velocity 0 mm/s
        y: force f using PI
        az: velocity 0 rad/s
    } until y force > 0.9 * f for 0.5 s => next
    move compliantly in f {
        x: velocity 0 mm/s
        y: force f using PI(speed = 71 %)
        az: velocity 0 rad/s
    } until time > 1 s => next
    move compliantly in f {
        x: velocity 0 mm/s
        y: force f using PI(speed = 50 %)
        az: velocity 0 rad/s
    } until time > 1 s => done
}
run approach
run approach(10 N)
