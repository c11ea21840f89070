robot {
    limit force 60 N
    limit torque 2000 N*mm
    limit velocity 100 mm/s
}
