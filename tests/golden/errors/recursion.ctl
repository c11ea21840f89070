task a { run b }
task b { run a }
task c { run c }
