// The preview page: compiles the scene's WGSL with WebGPU, draws it into the canvas with the
// camera, time and params in a uniform, builds the control panel from the scene's params, and
// swaps the pipeline when the server says the scene changed (keeping the camera), or shows the
// diagnostics over the last good image.
//
// Self-test modes (for the browser test): `?selftest=1&w=W&h=H&t=T` renders each new version at
// the scene's own camera at time T into a W×H texture and posts its pixels (and a moving camera
// as read back for orbiting) to /frame, or the diagnostics of a broken version; `?check=1` posts
// the WGSL compiler's messages for the scene.

import { Camera } from './camera.js';

const query = new URLSearchParams(location.search);
const selftest = query.has('selftest');
const check = query.has('check');
// `?still=1`: the first frame is also shown as an image over the canvas, for screenshots of
// the page by headless browsers (which may capture a WebGPU canvas blank).
const still = query.has('still');
const $ = (id) => document.getElementById(id);

const state = {
  device: null,
  context: null,
  pipeline: null,
  uniforms: null,
  bindGroup: null,
  scene: null,
  camera: null,
  params: [],
  time: 0,
  playing: false,
  dirty: true,
  version: 0,
  frameMs: null,
};

async function post(body) {
  await fetch('frame', { method: 'POST', body: JSON.stringify(body), headers: { 'Content-Type': 'application/json' } });
}

function showDiagnostics(list) {
  const box = $('diagnostics');
  if (!list || list.length === 0) {
    box.hidden = true;
    box.textContent = '';
    return;
  }
  box.textContent = list.map((d) => `${d.file}:${d.line}:${d.column}: ${d.severity}: ${d.message}`).join('\n');
  box.hidden = false;
}

function uniformSize(scene) {
  return 64 + 16 * scene.paramVec4s;
}

// The `SdfcView` uniform (preview.wgsl): camera, time, output, resolution, params.
function writeUniforms(buffer, camera, w, h, aov, time, params, vec4s) {
  const data = new ArrayBuffer(64 + 16 * vec4s);
  const f = new Float32Array(data);
  const u = new Uint32Array(data);
  f.set(camera.position, 0);
  f[3] = Math.tan((camera.fov * Math.PI) / 360);
  f.set(camera.target, 4);
  f[7] = time;
  f.set(camera.up, 8);
  u[11] = aov;
  f[12] = w;
  f[13] = h;
  u[14] = camera.follow ? 1 : 0;
  params.forEach((p, i) => (f[16 + i] = p));
  state.device.queue.writeBuffer(buffer, 0, data);
}

class CheckDone extends Error {}

async function build(scene) {
  const device = state.device;
  device.pushErrorScope('validation');
  const module = device.createShaderModule({ code: scene.wgsl });
  const info = await module.getCompilationInfo();
  const errors = info.messages.filter((m) => m.type === 'error');
  if (check) {
    // Only the browser's WGSL compiler is wanted: no pipeline (which SwiftShader would compile
    // again, slowly).
    await post({ version: state.version, kind: 'compilation', messages: info.messages.map((m) => ({ type: m.type, message: m.message, line: m.lineNum })) });
    await device.popErrorScope();
    throw new CheckDone();
  }
  if (errors.length > 0) {
    await device.popErrorScope();
    throw new Error(`the browser's WGSL compiler rejected the shader (a bug in sdfc): ${errors[0].lineNum}: ${errors[0].message}`);
  }
  // One layout for both pipelines, so that one bind group serves the draft and the full one.
  // A scene that imports a mesh reads its sampled grid from `sdfc_cull` at binding 2.
  const layoutEntries = [{ binding: 0, visibility: GPUShaderStage.VERTEX | GPUShaderStage.FRAGMENT, buffer: { type: 'uniform' } }];
  if (scene.data) {
    layoutEntries.push({ binding: 2, visibility: GPUShaderStage.FRAGMENT, buffer: { type: 'read-only-storage' } });
  }
  const bindGroupLayout = device.createBindGroupLayout({ entries: layoutEntries });
  const layout = device.createPipelineLayout({ bindGroupLayouts: [bindGroupLayout] });
  const descriptor = (entryPoint) => ({
    layout,
    vertex: { module, entryPoint: 'sdfc_preview_vs' },
    fragment: { module, entryPoint, targets: [{ format: 'rgba8unorm' }] },
    primitive: { topology: 'triangle-list' },
  });
  // The draft (no shadows, occlusion or reflections) draws first; the full pipeline builds in
  // the background and replaces it when ready (`state.full`).
  const pipeline = device.createRenderPipeline(descriptor('sdfc_preview_draft_fs'));
  const failure = await device.popErrorScope();
  if (failure) throw new Error(`the pipeline did not build: ${failure.message}`);
  const full = device.createRenderPipelineAsync(descriptor('sdfc_preview_fs'));
  const uniforms = device.createBuffer({ size: uniformSize(scene), usage: GPUBufferUsage.UNIFORM | GPUBufferUsage.COPY_DST });
  const entries = [{ binding: 0, resource: { buffer: uniforms } }];
  if (scene.data) {
    const words = new Uint32Array(scene.data);
    const data = device.createBuffer({ size: words.byteLength, usage: GPUBufferUsage.STORAGE | GPUBufferUsage.COPY_DST });
    device.queue.writeBuffer(data, 0, words);
    entries.push({ binding: 2, resource: { buffer: data } });
  }
  const bindGroup = device.createBindGroup({ layout: bindGroupLayout, entries });
  return { pipeline, full, draft: true, uniforms, bindGroup, module, cameraPipeline: null };
}

// The scene's camera at the current time and params, computed by the shader's own
// `sdfc_camera` (`sdfc_preview_camera`), so that orbiting a moving camera starts where it is.
async function sceneCameraNow() {
  const device = state.device;
  if (!state.cameraPipeline) {
    state.cameraPipeline = await device.createComputePipelineAsync({ layout: 'auto', compute: { module: state.module, entryPoint: 'sdfc_preview_camera' } });
  }
  const out = device.createBuffer({ size: 48, usage: GPUBufferUsage.STORAGE | GPUBufferUsage.COPY_SRC });
  const read = device.createBuffer({ size: 48, usage: GPUBufferUsage.COPY_DST | GPUBufferUsage.MAP_READ });
  const canvas = $('canvas');
  writeUniforms(state.uniforms, state.camera, canvas.width, canvas.height, 0, state.time, state.params, state.scene.paramVec4s);
  const bind = device.createBindGroup({
    layout: state.cameraPipeline.getBindGroupLayout(0),
    entries: [{ binding: 0, resource: { buffer: state.uniforms } }, { binding: 1, resource: { buffer: out } }],
  });
  const encoder = device.createCommandEncoder();
  const pass = encoder.beginComputePass();
  pass.setPipeline(state.cameraPipeline);
  pass.setBindGroup(0, bind);
  pass.dispatchWorkgroups(1);
  pass.end();
  encoder.copyBufferToBuffer(out, 0, read, 0, 48);
  device.queue.submit([encoder.finish()]);
  await read.mapAsync(GPUMapMode.READ);
  const v = Array.from(new Float32Array(read.getMappedRange()));
  read.unmap();
  return { position: v.slice(0, 3), target: v.slice(3, 6), up: v.slice(6, 9), fov: v[9] };
}

// Before the user moves a followed camera: take it over from where the scene's is now.
async function takeOver() {
  if (!state.camera.follow || state.takingOver) return;
  state.takingOver = true;
  try {
    state.camera.takeOver(await sceneCameraNow());
  } finally {
    state.takingOver = false;
  }
  state.dirty = true;
  updateCommand();
}

function draw(view, w, h, camera, aov, time, params) {
  writeUniforms(state.uniforms, camera, w, h, aov, time, params, state.scene.paramVec4s);
  const encoder = state.device.createCommandEncoder();
  const pass = encoder.beginRenderPass({ colorAttachments: [{ view, loadOp: 'clear', storeOp: 'store', clearValue: { r: 0, g: 0, b: 0, a: 1 } }] });
  pass.setPipeline(state.pipeline);
  pass.setBindGroup(0, state.bindGroup);
  pass.draw(3);
  pass.end();
  return encoder;
}

// Renders into a texture of its own and reads the RGBA8 pixels back (rows top to bottom).
async function readPixels(w, h, camera, aov, time, params) {
  const device = state.device;
  const texture = device.createTexture({ size: [w, h], format: 'rgba8unorm', usage: GPUTextureUsage.RENDER_ATTACHMENT | GPUTextureUsage.COPY_SRC });
  const stride = Math.ceil((w * 4) / 256) * 256;
  const buffer = device.createBuffer({ size: stride * h, usage: GPUBufferUsage.COPY_DST | GPUBufferUsage.MAP_READ });
  const encoder = draw(texture.createView(), w, h, camera, aov, time, params);
  encoder.copyTextureToBuffer({ texture }, { buffer, bytesPerRow: stride }, [w, h]);
  device.queue.submit([encoder.finish()]);
  await buffer.mapAsync(GPUMapMode.READ);
  const src = new Uint8Array(buffer.getMappedRange());
  const out = new Uint8Array(w * h * 4);
  for (let y = 0; y < h; y++) out.set(src.subarray(y * stride, y * stride + w * 4), y * w * 4);
  buffer.unmap();
  texture.destroy();
  return out;
}

function base64(bytes) {
  let s = '';
  for (let i = 0; i < bytes.length; i += 0x8000) s += String.fromCharCode(...bytes.subarray(i, i + 0x8000));
  return btoa(s);
}

function buildParams(scene) {
  const box = $('params');
  box.textContent = '';
  $('params-section').hidden = scene.params.length === 0;
  const previous = state.paramNames || [];
  const values = scene.params.map((p) => {
    const i = previous.indexOf(p.name);
    return i >= 0 ? Math.min(Math.max(state.params[i], p.min), p.max) : p.default;
  });
  scene.params.forEach((p, i) => {
    const row = document.createElement('div');
    row.className = 'param';
    const label = document.createElement('label');
    const value = document.createElement('span');
    value.textContent = ` ${values[i].toFixed(3)}`;
    label.textContent = p.name;
    label.append(value);
    const slider = document.createElement('input');
    slider.type = 'range';
    slider.min = p.min;
    slider.max = p.max;
    slider.step = (p.max - p.min) / 1000 || 0.001;
    slider.value = values[i];
    slider.oninput = () => {
      state.params[i] = parseFloat(slider.value);
      value.textContent = ` ${state.params[i].toFixed(3)}`;
      state.dirty = true;
      updateCommand();
    };
    row.append(label, slider);
    box.append(row);
  });
  state.params = values;
  state.paramNames = scene.params.map((p) => p.name);
}

function fmt(v) {
  return v.map((x) => +x.toFixed(4)).join(',');
}

function updateCommand() {
  if (!state.scene) return;
  const c = state.camera;
  const sets = state.scene.params.map((p, i) => ` --set ${p.name}=${+state.params[i].toFixed(4)}`).join('');
  // A followed camera is the scene's own: no camera flags.
  const camera = c.follow
    ? ''
    : ` --camera-position ${fmt(c.position)} --camera-target ${fmt(c.target)} --camera-up ${fmt(c.up)} --fov ${+c.fov.toFixed(3)}`;
  $('command').textContent = `sdfc render ${state.scene.file} -o preview.png${camera} --time ${+state.time.toFixed(3)}${sets}`;
}

async function load() {
  const t0 = performance.now();
  const response = await fetch('scene', { cache: 'no-store' });
  const body = await response.json();
  const t1 = performance.now();
  state.version = body.version;
  if (!body.ok) {
    showDiagnostics(body.diagnostics);
    if (selftest) await post({ version: body.version, kind: 'diagnostics', diagnostics: body.diagnostics });
    return;
  }
  const scene = body.scene;
  let built;
  try {
    built = await build(scene);
  } catch (e) {
    if (e instanceof CheckDone) return;
    showDiagnostics([{ file: scene.file, line: 0, column: 0, severity: 'internal error', message: e.message }]);
    if (selftest) await post({ version: body.version, kind: 'error', message: e.message });
    return;
  }
  Object.assign(state, built);
  // The full pipeline replaces the draft when it is ready, unless a newer scene came first.
  built.full.then(
    (p) => {
      if (state.module === built.module) {
        state.pipeline = p;
        state.draft = false;
        state.dirty = true;
      }
    },
    (e) => showDiagnostics([{ file: scene.file, line: 0, column: 0, severity: 'internal error', message: `the pipeline did not build: ${e.message}` }]),
  );
  const t2 = performance.now();
  const first = !state.scene;
  state.scene = scene;
  if (first) {
    state.camera = new Camera(scene.camera, scene.cameraMoves);
  } else {
    // A new camera item in the file moves the reset point; the current view stays (a followed
    // camera follows the new one).
    state.camera.home = { ...scene.camera, moves: scene.cameraMoves };
    if (state.camera.follow && !scene.cameraMoves) state.camera.reset();
    if (!state.camera.follow && scene.cameraMoves && !state.touched) state.camera.reset();
  }
  $('title').textContent = scene.name;
  buildParams(scene);
  showDiagnostics([]);
  updateCommand();
  state.dirty = true;
  if (still && first) {
    state.pipeline = await built.full;
    state.draft = false;
    $('scale').value = '1';
    resize();
    const canvas = $('canvas');
    const pixels = await readPixels(canvas.width, canvas.height, state.camera, 0, state.time, state.params);
    const out = document.createElement('canvas');
    out.width = canvas.width;
    out.height = canvas.height;
    out.getContext('2d').putImageData(new ImageData(new Uint8ClampedArray(pixels.buffer), canvas.width, canvas.height), 0, 0);
    out.style.cssText = 'position:absolute;inset:0;width:100%;height:100%';
    $('view').prepend(out);
    $('frame-time').textContent = 'still image';
  }
  if (selftest) {
    const w = parseInt(query.get('w') || '96', 10);
    const h = parseInt(query.get('h') || '54', 10);
    const t = parseFloat(query.get('t') || '0');
    const defaults = scene.params.map((p) => p.default);
    const home = new Camera(scene.camera, scene.cameraMoves);
    // The draft first, as the page shows it after an edit; then the full pipeline's frame,
    // which is the one posted.
    await readPixels(w, h, home, 0, t, defaults);
    const tDraft = performance.now();
    state.pipeline = await built.full;
    state.draft = false;
    const pixels = await readPixels(w, h, home, 0, t, defaults);
    // Where the time went, for bench/preview.sh: fetching the scene, building the draft
    // pipeline (the browser's shader compiler), the draft's first frame (with any compiling the
    // driver defers), the full pipeline's first frame after it, and two more frames (SwiftShader
    // still compiles during the second; the third is drawing alone).
    const t3 = performance.now();
    await readPixels(w, h, home, 0, t, defaults);
    const t4 = performance.now();
    await readPixels(w, h, home, 0, t, defaults);
    const ms = { scene: t1 - t0, build: t2 - t1, draft: tDraft - t2, frame: t3 - t2, again: t4 - t3, again2: performance.now() - t4 };
    // A moving camera as the page reads it back to start orbiting from.
    let camera = null;
    if (scene.cameraMoves) {
      Object.assign(state, { time: t, params: defaults });
      camera = await sceneCameraNow();
    }
    await post({ version: body.version, kind: 'frame', width: w, height: h, rgba: base64(pixels), ms, camera });
  }
}

function resize() {
  const canvas = $('canvas');
  const scale = parseFloat($('scale').value) * (window.devicePixelRatio || 1);
  const w = Math.max(1, Math.round(canvas.clientWidth * scale));
  const h = Math.max(1, Math.round(canvas.clientHeight * scale));
  if (canvas.width !== w || canvas.height !== h) {
    canvas.width = w;
    canvas.height = h;
    state.dirty = true;
  }
}

let last = performance.now();
function frame(now) {
  const dt = (now - last) / 1000;
  last = now;
  if (state.playing) {
    state.time = (state.time + dt) % parseFloat($('time').max);
    $('time').value = state.time;
    $('time-value').textContent = `${state.time.toFixed(2)} s`;
    state.dirty = true;
    updateCommand();
  }
  resize();
  if (state.pipeline && state.dirty) {
    state.dirty = false;
    const canvas = $('canvas');
    const t0 = performance.now();
    const encoder = draw(state.context.getCurrentTexture().createView(), canvas.width, canvas.height, state.camera, parseInt($('aov').value, 10), state.time, state.params);
    state.device.queue.submit([encoder.finish()]);
    state.device.queue.onSubmittedWorkDone().then(() => {
      state.frameMs = performance.now() - t0;
      const draft = state.draft ? ' (a draft: the full shader is still building)' : '';
      if (!still) $('frame-time').textContent = `${state.frameMs.toFixed(1)} ms per frame at ${canvas.width}×${canvas.height}${draft}`;
    });
  }
  requestAnimationFrame(frame);
}

function controls() {
  const canvas = $('canvas');
  let drag = null;
  canvas.addEventListener('contextmenu', (e) => e.preventDefault());
  canvas.addEventListener('pointerdown', (e) => {
    canvas.setPointerCapture(e.pointerId);
    drag = { x: e.clientX, y: e.clientY, pan: e.button === 2 || e.shiftKey };
    if (state.camera) {
      state.touched = true;
      takeOver();
    }
  });
  canvas.addEventListener('pointermove', (e) => {
    if (!drag || !state.camera || state.camera.follow) return;
    const dx = (e.clientX - drag.x) / canvas.clientHeight;
    const dy = (e.clientY - drag.y) / canvas.clientHeight;
    drag.x = e.clientX;
    drag.y = e.clientY;
    if (drag.pan) state.camera.pan(dx, dy);
    else state.camera.orbit(dx * 3, dy * 3);
    state.dirty = true;
    updateCommand();
  });
  canvas.addEventListener('pointerup', () => (drag = null));
  canvas.addEventListener('wheel', async (e) => {
    e.preventDefault();
    if (!state.camera) return;
    state.touched = true;
    await takeOver();
    state.camera.zoom(Math.exp(e.deltaY * 0.001));
    state.dirty = true;
    updateCommand();
  }, { passive: false });
  const reset = () => {
    if (!state.camera) return;
    state.touched = false;
    state.camera.reset();
    state.dirty = true;
    updateCommand();
  };
  $('reset').onclick = reset;
  window.addEventListener('keydown', (e) => {
    if ((e.key === 'r' || e.key === 'R') && e.target.tagName !== 'INPUT') reset();
  });
  $('aov').onchange = () => (state.dirty = true);
  $('scale').onchange = () => (state.dirty = true);
  $('play').onclick = () => {
    state.playing = !state.playing;
    $('play').textContent = state.playing ? 'Pause' : 'Play';
  };
  $('time').oninput = () => {
    state.time = parseFloat($('time').value);
    $('time-value').textContent = `${state.time.toFixed(2)} s`;
    state.dirty = true;
    updateCommand();
  };
  $('copy').onclick = () => navigator.clipboard?.writeText($('command').textContent);
  $('save').onclick = async () => {
    const canvas = $('canvas');
    const w = canvas.width;
    const h = canvas.height;
    const pixels = await readPixels(w, h, state.camera, parseInt($('aov').value, 10), state.time, state.params);
    const out = document.createElement('canvas');
    out.width = w;
    out.height = h;
    out.getContext('2d').putImageData(new ImageData(new Uint8ClampedArray(pixels.buffer), w, h), 0, 0);
    out.toBlob((blob) => {
      const a = document.createElement('a');
      a.href = URL.createObjectURL(blob);
      a.download = `${state.scene.name.replace(/\.sdf$/, '')}.png`;
      a.click();
    }, 'image/png');
  };
}

async function main() {
  if (!navigator.gpu) return unsupported();
  const adapter = await navigator.gpu.requestAdapter();
  if (!adapter) return unsupported();
  state.device = await adapter.requestDevice();
  state.context = $('canvas').getContext('webgpu');
  state.context.configure({ device: state.device, format: 'rgba8unorm', alphaMode: 'opaque' });
  controls();
  await load();
  const events = new EventSource('events');
  events.addEventListener('scene', (e) => {
    if (parseInt(e.data, 10) !== state.version) load();
  });
  requestAnimationFrame(frame);
}

async function unsupported() {
  $('unsupported').hidden = false;
  $('panel').hidden = true;
  const body = await (await fetch('scene')).json().catch(() => ({}));
  const file = body.scene?.file || 'scene.sdf';
  $('watch-command').textContent = `sdfc watch ${file} -o ${file.replace(/\.sdf$/, '')}.png`;
  if (selftest || check) {
    await post({ version: body.version || 0, kind: 'unsupported', shown: !$('unsupported').hidden, text: $('unsupported').textContent });
  }
}

main().catch((e) => {
  showDiagnostics([{ file: '', line: 0, column: 0, severity: 'error', message: String(e) }]);
  if (selftest || check) post({ version: state.version, kind: 'error', message: String(e) });
});
