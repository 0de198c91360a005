// The comparison solid for fidget, the same distance as csg.sdf: an exact box of side 1.2,
// minus a ball of radius 0.75, minus a vertical bore of radius 0.25.
let qx = abs(x) - 0.6;
let qy = abs(y) - 0.6;
let qz = abs(z) - 0.6;
let outside = sqrt(square(max(qx, 0)) + square(max(qy, 0)) + square(max(qz, 0)));
let inside = min(max(qx, max(qy, qz)), 0);
let cube = outside + inside;
let ball = sqrt(square(x) + square(y) + square(z)) - 0.75;
let bore = sqrt(square(x) + square(z)) - 0.25;
draw(max(cube, max(0 - ball, 0 - bore)));
