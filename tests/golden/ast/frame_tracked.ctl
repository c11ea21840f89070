frame contact {
    origin at tool
    orientation tracked
}
