# a force direction whose speed is capped: the law saturates at 30 mm/s
frame f { origin at tool  orientation fixed to tool }
move compliantly in f {
    x:  velocity 0 mm/s
    y:  force 20 N using PI limit 30 mm/s
    az: force 0 N*mm limit 0.1 rad/s
} until time > 1 s
