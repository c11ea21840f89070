robot {
    compliance { x: 0.2 mm/N  y: 0.25 mm/N, az: 0.0001 rad/(N*mm) }
}
