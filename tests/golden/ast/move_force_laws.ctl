move compliantly in f {
    x: force 0 N
    y: force 10 N using PI(kp = 0.75, ki = 8.3 /s)
    az: force 0 N*mm using state_feedback(speed = 71 %)
} until time > 1 s
