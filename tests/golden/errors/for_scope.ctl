# a `for` that ends a line after `or`: it holds the whole line; written in parentheses it says which
world wall
frame f { origin at tool orientation fixed to tool }
move compliantly in f { x: velocity 0 mm/s y: force 10 N az: velocity 0 rad/s } until time > 0.5 s or y force > 100 N for 1 s
move compliantly in f { x: velocity 0 mm/s y: force 10 N az: velocity 0 rad/s } until (time > 0.5 s or y force > 9 N) for 1 s
move compliantly in f { x: velocity 0 mm/s y: force 10 N az: velocity 0 rad/s } until time > 0.5 s or (y force > 9 N for 1 s)
move compliantly in f { x: velocity 0 mm/s y: force 10 N az: velocity 0 rad/s } until y force > 9 N for 1 s or time > 3 s
