# state feedback on the third-order model k0 h(s)/s, poles placed relative to omega_p
world wall
robot { position_loop omega = 11 rad/s, zeta = 0.75  compliance 0.32 mm/N  rate 100 Hz }
frame f { origin at tool  orientation fixed to tool }
move compliantly in f {
    x: velocity 0 mm/s
    y: force 10 N using state_feedback
    az: velocity 0 rad/s
} until time > 3 s => done
