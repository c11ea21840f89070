# retry with on fail, in a task and at the top level
frame f { origin at tool  orientation fixed to tool }
task push {
    retry 2 times {
        move compliantly in f { x: velocity 0 mm/s  y: velocity 5 mm/s  az: velocity 0 rad/s } until {
            y position > 10 mm => done
            y force > 40 N     => fail "jammed"
        }
    }
}
retry 3 times {
    run push
} on fail {
    move compliantly in f { x: velocity 0 mm/s  y: velocity -5 mm/s  az: velocity 0 rad/s } until time > 0.4 s
}
