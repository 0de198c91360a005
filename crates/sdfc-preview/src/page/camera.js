// The preview's camera: position, target and up as the scene's `camera` item has them, turned by
// orbiting about the target, panned, and zoomed, without recompiling (it is a uniform). A scene
// whose camera moves (with time or params) is followed (`follow`: the shader computes the
// scene's camera) until the user takes the camera over.

const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
const mul = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const norm = (a) => mul(a, 1 / Math.hypot(a[0], a[1], a[2]));

export class Camera {
  constructor(scene, moves = false) {
    this.home = { position: [...scene.position], target: [...scene.target], up: [...scene.up], fov: scene.fov, moves };
    this.reset();
  }

  reset() {
    this.position = [...this.home.position];
    this.target = [...this.home.target];
    this.up = [...this.home.up];
    this.fov = this.home.fov;
    this.follow = this.home.moves;
  }

  // Stops following the scene's camera, from where it is now (`c`: position, target, up, fov).
  takeOver(c) {
    this.position = c.position;
    this.target = c.target;
    this.up = c.up;
    this.fov = c.fov;
    this.follow = false;
  }

  // Orbit about the target: `dx` turns about the up axis, `dy` tilts, in radians.
  orbit(dx, dy) {
    const up = norm(this.up);
    let offset = sub(this.position, this.target);
    offset = rotate(offset, up, -dx);
    const right = norm(cross(offset, up));
    const tilted = rotate(offset, right, dy);
    // Stop short of the poles, where the view would flip.
    if (Math.abs(dot(norm(tilted), up)) < 0.995) offset = tilted;
    this.position = add(this.target, offset);
  }

  // Pan: move position and target together, by fractions of the view's height.
  pan(dx, dy) {
    const forward = norm(sub(this.target, this.position));
    const right = norm(cross(forward, this.up));
    const up = cross(right, forward);
    const d = Math.hypot(...sub(this.position, this.target)) * Math.tan((this.fov * Math.PI) / 360) * 2;
    const move = add(mul(right, -dx * d), mul(up, dy * d));
    this.position = add(this.position, move);
    this.target = add(this.target, move);
  }

  // Zoom: the distance to the target times `factor`.
  zoom(factor) {
    this.position = add(this.target, mul(sub(this.position, this.target), factor));
  }
}

// Rodrigues' rotation of `v` about the unit axis `k` by `angle` radians.
function rotate(v, k, angle) {
  const c = Math.cos(angle);
  const s = Math.sin(angle);
  return add(add(mul(v, c), mul(cross(k, v), s)), mul(k, dot(k, v) * (1 - c)));
}
