# `for` belongs to the comparison or parenthesised group before it; one that ends a line holds the line
frame f { origin at tool  orientation fixed to tool }
move compliantly in f { x: velocity 0 mm/s  y: force 10 N  az: velocity 0 rad/s } until {
    y force > 4.5 N for 0.2 s or time > 10 s              => done
    (x force > 1 N and y force < 2 N) for 0.1 s or time > 1 s => next
    not y force > 1 N for 0.5 s                            => fail "lost"
    time > 2 s or (y force > 1 N for 1 s)                  => done
    (y force > 1 N for 1 s) for 2 s                        => done
}
