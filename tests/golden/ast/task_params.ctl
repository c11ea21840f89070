task press(f, v = 5 mm/s) {
    run other
}
task other {}
