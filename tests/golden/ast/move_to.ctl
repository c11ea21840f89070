# free-space position moves: a world pose, a tool-relative one, a guarded one
move to world (30 mm, 10 mm, 10 deg) at 20 mm/s
move to tool (0 mm, -2 mm) at 20 mm/s
move to tool (0 mm, 40 mm) at 10 mm/s until y force > 2 N => next
move to world (0 mm, 0 mm) at 5 mm/s until {
    y force > 5 N for 0.1 s => done
    time > 10 s             => fail "no contact"
}
