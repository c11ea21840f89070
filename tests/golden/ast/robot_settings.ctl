robot {
    rate 50 Hz
    resolution 0.01 mm
    noise 0.05 N
}
