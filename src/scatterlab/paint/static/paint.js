// ScatterLab paint: inspect and paint with measured BRDFs (paper V) in WebGL2 through three.js.
// The world is ScatterLab's (z up, metres); the library computes ρ, f_max, the atlases and the SH
// coefficients (scatterlab.paint); this page renders, paints client-side and asks the server to save.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { VRButton } from 'three/addons/webxr/VRButton.js';
import * as GLSL from './shaders.js';

const MAX_MATERIALS = 64;
const token = new URLSearchParams(location.search).get('token');
const $ = (id) => document.getElementById(id);

function api(path) {
  return token ? `${path}${path.includes('?') ? '&' : '?'}token=${encodeURIComponent(token)}` : path;
}

async function request(path, options = {}) {
  const response = await fetch(api(path), options);
  if (!response.ok) {
    let text = `${response.status} ${response.statusText}`;
    try { text = (await response.json()).error || text; } catch (e) { /* not JSON */ }
    throw new Error(text);
  }
  return response;
}
const json = async (path, options) => (await request(path, options)).json();
const binary = async (path) => (await request(path)).arrayBuffer();

function say(text) { $('message').textContent = text || ''; }

// ---- renderer, camera, scene ---------------------------------------------------------------
const canvas = $('canvas');
const renderer = new THREE.WebGLRenderer({ canvas, antialias: false, preserveDrawingBuffer: true });
renderer.setPixelRatio(1);
renderer.toneMapping = THREE.NoToneMapping;
renderer.xr.enabled = true;
const gl = renderer.getContext();
const camera = new THREE.PerspectiveCamera(35, 1, 0.01, 200);
camera.up.set(0, 0, 1);
const controls = new OrbitControls(camera, canvas);
const scene = new THREE.Scene();
const root = new THREE.Group();  // ScatterLab's z-up world: the identity on a screen, stood on a table in VR
const object = new THREE.Group();  // move / turn / scale act here
root.add(object);
scene.add(root);

const uniforms = {
  atlas: { value: null }, envMap: { value: null }, sh: { value: Array.from({ length: 9 }, () => new THREE.Vector3()) },
  lightPosition: { value: new THREE.Vector3() }, lightIntensity: { value: 8 }, exposure: { value: 1 }, tone: { value: 1 },
  reflectionC: { value: 1 / Math.PI }, overrideLabel: { value: -1 }, labFromWorld: { value: new THREE.Matrix4() },
  labelMap: { value: labelTexture(new Uint16Array(1), 1) }, labelMapSize: { value: 0 },
  rho: { value: Array.from({ length: MAX_MATERIALS }, () => new THREE.Vector3()) },
  peakMean: { value: new Array(MAX_MATERIALS).fill(0) },
};
const surfaceMaterial = new THREE.ShaderMaterial({
  glslVersion: THREE.GLSL3, uniforms, vertexShader: GLSL.SURFACE_VERTEX,
  fragmentShader: GLSL.SURFACE_FRAGMENT(MAX_MATERIALS), side: THREE.DoubleSide,
});
const background = new THREE.Mesh(new THREE.SphereGeometry(100, 64, 32), new THREE.ShaderMaterial({
  glslVersion: THREE.GLSL3, uniforms, vertexShader: GLSL.BACKGROUND_VERTEX, fragmentShader: GLSL.BACKGROUND_FRAGMENT,
  side: THREE.BackSide, depthWrite: false,
}));
background.renderOrder = -1;
scene.add(background);
const lightMarker = new THREE.Mesh(new THREE.SphereGeometry(0.02, 12, 8), new THREE.MeshBasicMaterial({ color: 0xffee88 }));
root.add(lightMarker);

// labels: one per site — a vertex (the `label` attribute), or a texel of the label texture (paper V §3)
const state = { info: null, materials: [], atlases: [], environments: [], mesh: null, labels: null, sites: null,
                bucket: 0, undo: [], redo: [], stroke: null, frameMs: null, timer: 'cpu' };

// an R × R texture of uint16 labels, row 0 at v = 0 (no flip), fetched texel by texel
function labelTexture(labels, size) {
  const texture = new THREE.DataTexture(labels, size, size, THREE.RedIntegerFormat, THREE.UnsignedShortType);
  texture.internalFormat = 'R16UI';
  texture.minFilter = texture.magFilter = THREE.NearestFilter; texture.generateMipmaps = false;
  texture.unpackAlignment = 1;
  texture.needsUpdate = true;
  return texture;
}

// ---- loading -------------------------------------------------------------------------------
async function loadMesh() {
  const { labels_on: labelsOn, texture_size: size } = state.info.mesh;
  const parts = ['positions', 'normals', 'uv', 'indices', 'labels', ...(labelsOn === 'texture' ? ['sites'] : [])];
  const [positions, normals, uv, indices, labels, sites] = await Promise.all(
    parts.map((part) => binary(`/api/mesh/${part}.bin`)));
  const geometry = new THREE.BufferGeometry();
  const vertices = new Float32Array(positions);
  state.labels = new Uint16Array(labels);
  state.sites = sites ? new Float32Array(sites) : vertices;
  state.grid = siteGrid(state.sites);
  geometry.setAttribute('position', new THREE.BufferAttribute(vertices, 3));
  geometry.setAttribute('normal', new THREE.BufferAttribute(new Float32Array(normals), 3));
  geometry.setAttribute('uv', new THREE.BufferAttribute(new Float32Array(uv), 2));
  geometry.setAttribute('label', new THREE.BufferAttribute(sites ? new Uint16Array(vertices.length / 3) : state.labels, 1));
  geometry.setIndex(new THREE.BufferAttribute(new Uint32Array(indices), 1));
  uniforms.labelMap.value.dispose();
  uniforms.labelMap.value = sites ? labelTexture(state.labels, size) : labelTexture(new Uint16Array(1), 1);
  uniforms.labelMapSize.value = sites ? size : 0;
  $('labels-on').textContent = sites ? `paint goes into a ${size}×${size} label texture` : 'paint goes on the vertices';
  geometry.computeBoundingSphere();
  if (state.mesh) { object.remove(state.mesh); state.mesh.geometry.dispose(); }
  state.mesh = new THREE.Mesh(geometry, surfaceMaterial);
  object.add(state.mesh);
  state.undo = []; state.redo = [];
  state.labelsVersion = (state.labelsVersion || 0) + 1;
  const sphere = geometry.boundingSphere;
  controls.target.copy(sphere.center);
  camera.position.copy(sphere.center).add(new THREE.Vector3(0, -3.4 * sphere.radius, 0.6 * sphere.radius));
  controls.update();
}

async function loadMaterial(index) {
  const data = new Float32Array(await binary(`/api/material/${index}/atlas.bin`));
  state.atlases[index] = data;
}

function buildAtlasTexture() {
  const [height, width] = state.info.atlas_shape;
  const layer = width * height * 4;
  const data = new Float32Array(layer * state.atlases.length);
  state.atlases.forEach((a, i) => data.set(a, i * layer));
  const texture = new THREE.DataArrayTexture(data, width, height, state.atlases.length);
  texture.format = THREE.RGBAFormat; texture.type = THREE.FloatType;
  texture.minFilter = texture.magFilter = THREE.NearestFilter; texture.generateMipmaps = false;
  texture.needsUpdate = true;
  if (uniforms.atlas.value) uniforms.atlas.value.dispose();
  uniforms.atlas.value = texture;
  state.materials.forEach((m, i) => {
    uniforms.rho.value[i].set(...m.rho);
    uniforms.peakMean.value[i] = (m.f_max[0] + m.f_max[1] + m.f_max[2]) / 3;
  });
}

async function loadEnvironment(index) {
  const info = state.info.environments[index];
  const [height, width] = info.shape;
  const data = new Float32Array(await binary(`/api/environment/${index}.bin`));
  const half = new Uint16Array(data.length);
  for (let i = 0; i < data.length; i++) half[i] = THREE.DataUtils.toHalfFloat(data[i]);
  const texture = new THREE.DataTexture(half, width, height, THREE.RGBAFormat, THREE.HalfFloatType);
  texture.wrapS = THREE.RepeatWrapping; texture.wrapT = THREE.ClampToEdgeWrapping;
  texture.minFilter = texture.magFilter = THREE.LinearFilter; texture.generateMipmaps = false;
  texture.needsUpdate = true;
  if (uniforms.envMap.value) uniforms.envMap.value.dispose();
  uniforms.envMap.value = texture;
  info.sh.forEach((c, k) => uniforms.sh.value[k].set(...c));
}

function showBuckets() {
  for (const id of ['compare-a', 'compare-b']) {
    const chosen = $(id).value;
    $(id).replaceChildren(...state.materials.map((m, i) => new Option(m.name, i)));
    $(id).value = chosen || (id === 'compare-b' ? String(Math.min(1, state.materials.length - 1)) : '0');
  }
  const list = $('buckets');
  list.replaceChildren();
  state.materials.forEach((m, i) => {
    const row = document.createElement('div');
    row.className = 'bucket' + (i === state.bucket ? ' active' : '');
    row.dataset.index = i;
    row.innerHTML = `<img alt=""><span></span>`;
    row.querySelector('img').src = api(`/api/material/${i}/swatch.png`);
    row.querySelector('span').textContent = `${m.name}  ρ̄ ${m.rho_avg.toFixed(2)}`;
    row.title = `ρ = ${m.rho.map((v) => v.toFixed(3)).join(', ')}; f_max = ${m.f_max.map((v) => v.toFixed(1)).join(', ')} sr⁻¹`;
    row.onclick = () => { state.bucket = i; showBuckets(); };
    list.appendChild(row);
  });
}

function showSaved() {
  $('saved').replaceChildren(...state.info.saved.map((n) => new Option(n, n)));
}

async function start() {
  state.info = await json('/api/state');
  state.materials = state.info.materials;
  await Promise.all(state.materials.map((_, i) => loadMaterial(i)));
  buildAtlasTexture();
  $('environment').replaceChildren(...state.info.environments.map((e, i) => new Option(e.name, i)));
  await loadEnvironment(0);
  await loadMesh();
  $('reflection-c').value = state.info.default_c;
  showBuckets(); showSaved(); readControls();
  if (navigator.xr && await navigator.xr.isSessionSupported('immersive-vr').catch(() => false)) {
    $('vr').appendChild(VRButton.createButton(renderer));
  }
  resize();
  renderer.setAnimationLoop(loop);
}

// ---- controls ------------------------------------------------------------------------------
// the point light at an azimuth (0 looks along +y), the elevation slider's angle, 2.5 radii from the model
function lightAt(azimuth) {
  const el = THREE.MathUtils.degToRad(Number($('light-elevation').value));
  const centre = state.mesh ? state.mesh.geometry.boundingSphere.center : new THREE.Vector3();
  const distance = 2.5 * (state.mesh ? state.mesh.geometry.boundingSphere.radius : 1);
  return new THREE.Vector3(Math.sin(azimuth) * Math.cos(el), -Math.cos(azimuth) * Math.cos(el), Math.sin(el))
    .multiplyScalar(distance).add(centre);
}

function readControls() {
  const radians = (id) => THREE.MathUtils.degToRad(Number($(id).value));
  object.rotation.set(0, 0, radians('turn'));
  object.scale.setScalar(Number($('scale').value));
  object.position.set(Number($('move-x').value), Number($('move-y').value), Number($('lift').value));
  uniforms.lightPosition.value.copy(lightAt(radians('light-azimuth')));
  state.lightB = lightAt(radians('light-b-azimuth'));
  state.compare = $('compare').value;
  $('compare-materials').style.display = state.compare === 'materials' ? '' : 'none';
  $('compare-lights').style.display = state.compare === 'lights' ? '' : 'none';
  lightMarker.position.copy(uniforms.lightPosition.value);
  uniforms.lightIntensity.value = Number($('light-intensity').value);
  uniforms.exposure.value = Math.pow(2, Number($('exposure').value));
  uniforms.tone.value = Number($('tone').value);
  uniforms.reflectionC.value = Number($('reflection-c').value);
  $('c-value').textContent = uniforms.reflectionC.value.toFixed(2);
  $('brush-value').textContent = Number($('brush').value).toFixed(2);
  const painting = document.querySelector('input[name=tool]:checked').value === 'paint';
  controls.mouseButtons = { LEFT: painting ? null : THREE.MOUSE.ROTATE, MIDDLE: THREE.MOUSE.DOLLY, RIGHT: THREE.MOUSE.ROTATE };
  state.dirty = true;
}
for (const id of ['turn', 'scale', 'move-x', 'move-y', 'lift', 'light-azimuth', 'light-elevation', 'light-intensity', 'exposure', 'tone',
                  'reflection-c', 'brush', 'light-b-azimuth', 'compare', 'compare-a', 'compare-b']) {
  $(id).addEventListener('input', readControls);
}
document.querySelectorAll('input[name=tool]').forEach((r) => r.addEventListener('change', readControls));
controls.addEventListener('change', () => { state.dirty = true; });
$('environment').addEventListener('change', async (e) => { await loadEnvironment(Number(e.target.value)); state.dirty = true; });

// ---- painting (paper V: a brush sphere against the model's vertices) -------------------------
const raycaster = new THREE.Raycaster();

function dab(clientX, clientY) {
  const rect = canvas.getBoundingClientRect();
  const ndc = new THREE.Vector2(((clientX - rect.left) / rect.width) * 2 - 1, -((clientY - rect.top) / rect.height) * 2 + 1);
  raycaster.setFromCamera(ndc, camera);
  return dabAlongRay();
}

// a dab where a ray in three.js' world (a VR controller's) meets the model
function paintAlongRay(origin, direction) {
  raycaster.ray.origin.copy(origin);
  raycaster.ray.direction.copy(direction).normalize();
  return dabAlongRay();
}

// a dab where the raycaster's ray (a mouse's, or a VR controller's) meets the model
function dabAlongRay() {
  const hit = raycaster.intersectObject(state.mesh, false)[0];
  if (!hit) return 0;
  const centre = state.mesh.worldToLocal(hit.point.clone());
  return paintSphere(centre, Number($('brush').value) / object.scale.x, state.bucket);
}

// the sites in a uniform grid of cells (a counting sort by cell), so that a dab visits only the cells
// its sphere overlaps: a million texels would cost ~20 ms a dab one by one, too slow for VR's 11 ms
const GRID_CELLS = 32;  // along the sites' longest side
function siteGrid(p) {
  const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i < p.length; i += 3) {
    if (p[i] !== p[i]) continue;  // NaN: a texel off the UV charts
    for (let a = 0; a < 3; a++) { lo[a] = Math.min(lo[a], p[i + a]); hi[a] = Math.max(hi[a], p[i + a]); }
  }
  const cell = Math.max(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2], 1e-9) / GRID_CELLS;
  const dims = [0, 1, 2].map((a) => Math.max(1, Math.floor((hi[a] - lo[a]) / cell) + 1));
  const cellOf = (i) => {
    if (p[i] !== p[i]) return -1;
    const c = [0, 1, 2].map((a) => Math.min(dims[a] - 1, Math.floor((p[i + a] - lo[a]) / cell)));
    return (c[2] * dims[1] + c[1]) * dims[0] + c[0];
  };
  const start = new Uint32Array(dims[0] * dims[1] * dims[2] + 1), cells = new Int32Array(p.length / 3);
  for (let i = 0; i < cells.length; i++) { cells[i] = cellOf(3 * i); if (cells[i] >= 0) start[cells[i] + 1]++; }
  for (let c = 1; c < start.length; c++) start[c] += start[c - 1];
  const order = new Uint32Array(start[start.length - 1]), fill = start.slice(0, -1);
  for (let i = 0; i < cells.length; i++) if (cells[i] >= 0) order[fill[cells[i]]++] = i;
  return { lo, cell, dims, start, order };
}

// the sites (vertices or texels' points; NaN never) within radius of centre (object space) take label;
// returns how many changed
function paintSphere(centre, radius, label) {
  const p = state.sites, labels = state.labels, r2 = radius * radius, g = state.grid;
  const c = [centre.x, centre.y, centre.z];
  const from = [0, 1, 2].map((a) => Math.max(0, Math.floor((c[a] - radius - g.lo[a]) / g.cell)));
  const to = [0, 1, 2].map((a) => Math.min(g.dims[a] - 1, Math.floor((c[a] + radius - g.lo[a]) / g.cell)));
  let changed = 0;
  for (let z = from[2]; z <= to[2]; z++) for (let y = from[1]; y <= to[1]; y++) for (let x = from[0]; x <= to[0]; x++) {
    const cellIndex = (z * g.dims[1] + y) * g.dims[0] + x;
    for (let k = g.start[cellIndex], end = g.start[cellIndex + 1]; k < end; k++) {
      const i = g.order[k];
      const dx = p[3 * i] - c[0], dy = p[3 * i + 1] - c[1], dz = p[3 * i + 2] - c[2];
      if (dx * dx + dy * dy + dz * dz <= r2 && labels[i] !== label) {
        if (state.stroke && !state.stroke.has(i)) state.stroke.set(i, labels[i]);
        labels[i] = label;
        changed++;
      }
    }
  }
  if (changed) labelsChanged();
  return changed;
}

// every change of the labels: upload them, redraw, and count it (the ground truth restarts on a new count)
function labelsChanged() {
  if (uniforms.labelMapSize.value) uniforms.labelMap.value.needsUpdate = true;
  else state.mesh.geometry.attributes.label.needsUpdate = true;
  state.dirty = true;
  state.labelsVersion = (state.labelsVersion || 0) + 1;
}

function endStroke() {
  if (state.stroke && state.stroke.size) {
    const indices = Uint32Array.from(state.stroke.keys());
    const before = Uint16Array.from(state.stroke.values());
    const after = Uint16Array.from(indices, (i) => state.labels[i]);
    state.undo.push({ indices, before, after });
    state.redo = [];
  }
  state.stroke = null;
}

function step(from, to, key) {
  const stroke = from.pop();
  if (!stroke) return false;
  stroke.indices.forEach((i, k) => { state.labels[i] = stroke[key][k]; });
  to.push(stroke);
  labelsChanged();
  return true;
}
const undo = () => step(state.undo, state.redo, 'before');
const redo = () => step(state.redo, state.undo, 'after');
$('undo').onclick = undo;
$('redo').onclick = redo;
addEventListener('keydown', (e) => {
  if ((e.ctrlKey || e.metaKey) && e.key === 'z') { e.preventDefault(); undo(); }
  if ((e.ctrlKey || e.metaKey) && e.key === 'y') { e.preventDefault(); redo(); }
});

function painting() { return document.querySelector('input[name=tool]:checked').value === 'paint'; }
canvas.addEventListener('pointerdown', (e) => {
  if (e.button !== 0 || !painting() || !state.mesh) return;
  state.stroke = new Map();
  canvas.setPointerCapture(e.pointerId);
  dab(e.clientX, e.clientY);
});
canvas.addEventListener('pointermove', (e) => { if (state.stroke) dab(e.clientX, e.clientY); });
canvas.addEventListener('pointerup', endStroke);
canvas.addEventListener('pointercancel', endStroke);
canvas.addEventListener('contextmenu', (e) => e.preventDefault());

// ---- VR (WebXR): a controller's trigger paints along its ray, its grip picks the next bucket, ----
// ---- A/X undoes and B/Y redoes; the model stands on a table 1 m high, 0.6 m in front ----------
const xrControllers = [];
for (const index of [0, 1]) {
  const controller = renderer.xr.getController(index);
  controller.add(new THREE.Line(new THREE.BufferGeometry().setFromPoints([new THREE.Vector3(), new THREE.Vector3(0, 0, -2)]),
                                new THREE.LineBasicMaterial({ color: 0xffcc66 })));
  controller.addEventListener('connected', (e) => { controller.userData.source = e.data; });
  controller.addEventListener('selectstart', () => { controller.userData.painting = true; state.stroke = new Map(); });
  controller.addEventListener('selectend', () => { controller.userData.painting = false; endStroke(); });
  controller.addEventListener('squeezestart', () => { state.bucket = (state.bucket + 1) % state.materials.length; showBuckets(); });
  scene.add(controller);
  xrControllers.push(controller);
}

function xrInput() {
  const rotation = new THREE.Matrix4();
  for (const c of xrControllers) {
    if (c.userData.painting && state.mesh) {  // the controller's ray runs along its −z
      rotation.extractRotation(c.matrixWorld);
      paintAlongRay(new THREE.Vector3().setFromMatrixPosition(c.matrixWorld), new THREE.Vector3(0, 0, -1).applyMatrix4(rotation));
    }
    const pad = c.userData.source && c.userData.source.gamepad;
    if (pad) {  // xr-standard mapping: buttons 4 and 5 are A/B (or X/Y)
      const pressed = [4, 5].map((b) => Boolean(pad.buttons[b] && pad.buttons[b].pressed));
      const before = c.userData.pressed || [false, false];
      if (pressed[0] && !before[0]) undo();
      if (pressed[1] && !before[1]) redo();
      c.userData.pressed = pressed;
    }
  }
}

function placeRoot(inVR) {
  root.position.set(0, 0, 0); root.rotation.set(0, 0, 0); root.scale.setScalar(1);
  if (inVR && state.mesh) {
    const sphere = state.mesh.geometry.boundingSphere;
    const size = 0.15 / (sphere.radius * object.scale.x);  // a model 30 cm across
    root.rotation.set(-Math.PI / 2, 0, 0);  // ScatterLab's z up → WebXR's y up
    root.scale.setScalar(size);
    const centre = sphere.center.clone().multiplyScalar(size).applyEuler(root.rotation);
    root.position.set(0, 1.0 + 0.15, -0.6).sub(centre);
  }
  root.updateMatrixWorld(true);
  uniforms.labFromWorld.value.copy(root.matrixWorld).invert();
  state.dirty = true;
}
renderer.xr.addEventListener('sessionstart', () => placeRoot(true));
renderer.xr.addEventListener('sessionend', () => placeRoot(false));

// ---- uploads, save, load -------------------------------------------------------------------
$('upload-material').addEventListener('change', async (e) => {
  const file = e.target.files[0];
  e.target.value = '';
  if (!file) return;
  const name = file.name.replace(/\.binary$/i, '').replace(/[^A-Za-z0-9._-]/g, '-').slice(0, 64) || 'material';
  try {
    say(`reading ${file.name} …`);
    const added = await json(`/api/material?name=${encodeURIComponent(name)}`, { method: 'POST', body: file });
    state.materials.push(added.material);
    await loadMaterial(added.index);
    buildAtlasTexture(); showBuckets(); say(`added ${added.material.name}`);
  } catch (error) { say(`could not add ${file.name}: ${error.message}`); }
});

$('upload-mesh').addEventListener('change', async (e) => {
  const file = e.target.files[0];
  e.target.value = '';
  if (!file) return;
  try {
    say(`reading ${file.name} …`);
    state.info = await json(`/api/mesh?name=${encodeURIComponent(file.name)}`, { method: 'POST', body: file });
    await loadMesh(); readControls(); say(`loaded ${file.name}: ${state.info.mesh.face_count} triangles`);
  } catch (error) { say(`could not load ${file.name}: ${error.message}`); }
});

async function save(name, overwrite = false) {
  await request('/api/labels', { method: 'PUT', body: state.labels });
  const result = await json(`/api/save?name=${encodeURIComponent(name)}${overwrite ? '&overwrite=1' : ''}`, { method: 'POST' });
  state.info.saved = result.paintings; showSaved();
  return result.saved;
}
async function load(name) {
  state.info = await json(`/api/load?name=${encodeURIComponent(name)}`, { method: 'POST' });
  await loadMesh(); readControls();
}
$('save').onclick = async () => {
  const name = $('save-name').value.trim();
  try { say(`saved ${await save(name)}`); } catch (error) {
    if (/exists/.test(error.message) && confirm(`${name} exists. Replace it?`)) say(`saved ${await save(name, true)}`);
    else say(`not saved: ${error.message}`);
  }
};
$('load').onclick = async () => {
  try { await load($('saved').value); say(`loaded ${$('saved').value}`); } catch (error) { say(`not loaded: ${error.message}`); }
};

// ---- ground truth: the same view path traced by the server (paper V's debugging purpose) ----------
function currentView(scale = 0.5) {
  object.updateMatrix();
  const m = object.matrix.elements;  // column-major: the placement in ScatterLab's world (root is the identity on screen)
  const rowMajor = [0, 1, 2, 3].flatMap((r) => [0, 1, 2, 3].map((c) => m[4 * c + r]));
  const w = Math.max(16, Math.round(canvas.width * scale)), h = Math.max(16, Math.round(canvas.height * scale));
  return { eye: camera.position.toArray(), target: controls.target.toArray(), up: camera.up.toArray(),
           fov_y_deg: camera.fov, width: w, height: h, object_to_world: rowMajor,
           light_position: uniforms.lightPosition.value.toArray(), light_intensity: uniforms.lightIntensity.value };
}

async function truthPass(passes = 1) {
  await request('/api/labels', { method: 'PUT', body: state.labels });
  const body = JSON.stringify({ view: currentView(), environment: Number($('environment').value), passes,
                                exposure: uniforms.exposure.value, tone: uniforms.tone.value });
  const response = await request('/api/truth', { method: 'POST', body, headers: { 'Content-Type': 'application/json' } });
  const samples = Number(response.headers.get('X-Samples'));
  const url = URL.createObjectURL(await response.blob());
  const image = $('truth-image');
  await new Promise((resolve, reject) => { image.onload = resolve; image.onerror = reject; image.src = url; });
  URL.revokeObjectURL(url);
  $('truth-caption').textContent = `ground truth, ${samples} spp`;
  difference(image);
  return samples;
}

function difference(image) {
  // the page's frame scaled to the truth's size, against the truth, in display values
  render();
  const w = image.naturalWidth, h = image.naturalHeight;
  const scratch = document.createElement('canvas');
  scratch.width = w; scratch.height = h;
  const ctx = scratch.getContext('2d', { willReadFrequently: true });
  ctx.drawImage(canvas, 0, 0, w, h);
  const page = ctx.getImageData(0, 0, w, h);
  ctx.drawImage(image, 0, 0);
  const truth = ctx.getImageData(0, 0, w, h);
  const out = $('difference');
  out.width = w; out.height = h;
  const diff = out.getContext('2d').createImageData(w, h);
  let sum = 0, centre = 0, centrePixels = 0;
  for (let i = 0; i < diff.data.length; i += 4) {
    const x = (i / 4) % w, y = Math.floor(i / 4 / w);
    const inCentre = Math.abs(x + 0.5 - w / 2) < 0.05 * w && Math.abs(y + 0.5 - h / 2) < 0.05 * h;
    for (let c = 0; c < 3; c++) {
      const d = Math.abs(page.data[i + c] - truth.data[i + c]);
      diff.data[i + c] = Math.min(255, 4 * d); sum += d;
      if (inCentre) centre += d;
    }
    if (inCentre) centrePixels++;
    diff.data[i + 3] = 255;
  }
  out.getContext('2d').putImageData(diff, 0, 0);
  // mean |page − truth| in display values (0 … 1), over the frame and over its central tenth
  state.truthDifference = sum / (3 * w * h * 255);
  state.truthCentreDifference = centre / (3 * centrePixels * 255);
}

const TRUTH_SPP = 1024;  // enough: the loop then waits for the view (or the labels) to change
async function truthLoop() {
  let last = null, samples = 0;
  while ($('truth').checked) {
    const now = JSON.stringify([currentView(), state.labelsVersion,
                                $('environment').value, uniforms.exposure.value, uniforms.tone.value]);
    if (now === last && samples >= TRUTH_SPP) { await new Promise((r) => setTimeout(r, 300)); continue; }
    last = now;
    try { samples = await truthPass(1); } catch (error) { say(`ground truth: ${error.message}`); $('truth').checked = false; }
  }
  $('inspect').classList.remove('on');
}
$('truth').addEventListener('change', () => {
  if ($('truth').checked) { $('inspect').classList.add('on'); truthLoop(); }
});

// ---- frames --------------------------------------------------------------------------------
const timerExt = gl.getExtension('EXT_disjoint_timer_query_webgl2');
let query = null;
function resize() {
  const { clientWidth: w, clientHeight: h } = canvas;
  if (canvas.width !== w || canvas.height !== h) {
    renderer.setSize(w, h, false);
    camera.aspect = w / h; camera.updateProjectionMatrix(); state.dirty = true;
  }
}
addEventListener('resize', resize);

// the frame: the whole view, or two halves side by side (two materials, or two lights)
function draw() {
  if (state.compare === 'off' || !state.compare || renderer.xr.isPresenting) { renderer.render(scene, camera); return; }
  const w = canvas.width, h = canvas.height, half = Math.floor(w / 2), aspect = camera.aspect;
  const light = uniforms.lightPosition.value.clone();
  camera.aspect = half / h; camera.updateProjectionMatrix();
  renderer.setScissorTest(true);
  for (const side of [0, 1]) {
    renderer.setViewport(side * half, 0, half, h); renderer.setScissor(side * half, 0, half, h);
    if (state.compare === 'materials') uniforms.overrideLabel.value = Number($(side ? 'compare-b' : 'compare-a').value);
    else if (side) uniforms.lightPosition.value.copy(state.lightB);
    lightMarker.position.copy(uniforms.lightPosition.value);
    renderer.render(scene, camera);
  }
  renderer.setScissorTest(false); renderer.setViewport(0, 0, w, h);
  uniforms.overrideLabel.value = -1; uniforms.lightPosition.value.copy(light); lightMarker.position.copy(light);
  camera.aspect = aspect; camera.updateProjectionMatrix();
}

function render() {
  const t0 = performance.now();
  let started = false;
  if (timerExt && !query) { query = gl.createQuery(); gl.beginQuery(timerExt.TIME_ELAPSED_EXT, query); started = true; }
  draw();
  if (started) gl.endQuery(timerExt.TIME_ELAPSED_EXT);
  if (!timerExt) { gl.finish(); state.frameMs = performance.now() - t0; state.timer = 'cpu'; }
  if (query && gl.getQueryParameter(query, gl.QUERY_RESULT_AVAILABLE)) {
    if (!gl.getParameter(timerExt.GPU_DISJOINT_EXT)) { state.frameMs = gl.getQueryParameter(query, gl.QUERY_RESULT) / 1e6; state.timer = 'gpu'; }
    gl.deleteQuery(query); query = null;
  }
  state.frames = (state.frames || 0) + 1;
  $('stats').textContent = state.frameMs == null ? '' : `${state.frameMs.toFixed(2)} ms/frame (${state.timer})`;
}

function loop() {
  if (!state.mesh) return;
  if (renderer.xr.isPresenting) xrInput();
  if (renderer.xr.isPresenting || state.dirty || state.continuous) { state.dirty = false; render(); }
}

// ---- hooks for tests and benchmarks (window.scatterlab) ------------------------------------
function evaluateBRDF(layer, wi, wo) {
  // f for pairs of local directions [[x, y, z], …] by the page's shader, read back as float32
  const count = wi.length;
  const pairs = new Float32Array(count * 2 * 4);
  for (let i = 0; i < count; i++) { pairs.set([...wi[i], 0], 4 * i); pairs.set([...wo[i], 0], 4 * (count + i)); }
  const pairsTexture = new THREE.DataTexture(pairs, count, 2, THREE.RGBAFormat, THREE.FloatType);
  pairsTexture.needsUpdate = true;
  const target = new THREE.WebGLRenderTarget(count, 1, { type: THREE.FloatType, format: THREE.RGBAFormat,
    minFilter: THREE.NearestFilter, magFilter: THREE.NearestFilter, depthBuffer: false });
  const quad = new THREE.Mesh(new THREE.PlaneGeometry(2, 2), new THREE.ShaderMaterial({
    glslVersion: THREE.GLSL3, vertexShader: GLSL.READBACK_VERTEX, fragmentShader: GLSL.READBACK_FRAGMENT,
    uniforms: { atlas: uniforms.atlas, pairs: { value: pairsTexture }, layer: { value: layer } } }));
  const readScene = new THREE.Scene();
  readScene.add(quad);
  const xr = renderer.xr.enabled;
  renderer.xr.enabled = false;
  renderer.setRenderTarget(target);
  renderer.render(readScene, new THREE.Camera());
  const out = new Float32Array(count * 4);
  renderer.readRenderTargetPixels(target, 0, 0, count, 1, out);
  renderer.setRenderTarget(null);
  renderer.xr.enabled = xr;
  target.dispose(); pairsTexture.dispose(); quad.geometry.dispose(); quad.material.dispose();
  return Array.from({ length: count }, (_, i) => [out[4 * i], out[4 * i + 1], out[4 * i + 2]]);
}

function frameHash() {
  render();
  const pixels = new Uint8Array(canvas.width * canvas.height * 4);
  gl.readPixels(0, 0, canvas.width, canvas.height, gl.RGBA, gl.UNSIGNED_BYTE, pixels);
  const w = canvas.width, half = Math.floor(w / 2);
  let hash = 2166136261 >>> 0, lit = 0;
  const halves = [2166136261 >>> 0, 2166136261 >>> 0];  // each half's own hash, for side-by-side views
  for (let i = 0; i < pixels.length; i++) {
    hash = Math.imul(hash ^ pixels[i], 16777619) >>> 0;
    const x = Math.floor(i / 4) % w;
    if (x < 2 * half) halves[x < half ? 0 : 1] = Math.imul(halves[x < half ? 0 : 1] ^ pixels[i], 16777619) >>> 0;
  }
  for (let i = 0; i < pixels.length; i += 4) if (pixels[i] + pixels[i + 1] + pixels[i + 2] > 30) lit++;
  return { hash, lit, width: w, height: canvas.height, halves };
}

window.scatterlab = {
  ready: start().then(() => true, (error) => { say(`the page could not start: ${error.message}`); throw error; }),
  state, uniforms, camera, object, render, frameHash, evaluateBRDF, paintSphere, undo, redo, save, load, truthPass,
  paintAlongRay: (origin, direction) => paintAlongRay(new THREE.Vector3(...origin), new THREE.Vector3(...direction)),
  placeRoot,
  endStroke, labelsChanged, beginStroke: () => { state.stroke = new Map(); },
  reflectionFactor: (i, c) => {
    const m = state.materials[i], peak = (m.f_max[0] + m.f_max[1] + m.f_max[2]) / 3;
    return m.rho_avg > 0 ? Math.min(1, Math.max(0, peak / (c * m.rho_avg) - 1)) : 0;
  },
  frameTimes: async (frames) => {
    // `frames` frames back to back: wall ms of each (a 1-pixel readPixels waits for the frame: Chromium's
    // gl.finish does not), and the GPU's own ms where the timer-query extension is offered
    const wall = [], queries = [], pixel = new Uint8Array(4);
    for (let i = 0; i < frames; i++) {
      const t0 = performance.now();
      const q = timerExt ? gl.createQuery() : null;
      if (q) gl.beginQuery(timerExt.TIME_ELAPSED_EXT, q);
      draw();
      if (q) { gl.endQuery(timerExt.TIME_ELAPSED_EXT); queries.push(q); }
      gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, pixel);
      wall.push(performance.now() - t0);
    }
    const gpu = [];
    for (const q of queries) {
      while (!gl.getQueryParameter(q, gl.QUERY_RESULT_AVAILABLE)) await new Promise((r) => setTimeout(r, 5));
      if (!gl.getParameter(timerExt.GPU_DISJOINT_EXT)) gpu.push(gl.getQueryParameter(q, gl.QUERY_RESULT) / 1e6);
      gl.deleteQuery(q);
    }
    return { wall, gpu };
  },
};
