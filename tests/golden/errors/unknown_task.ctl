task follow {}
run folow
