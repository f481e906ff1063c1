// net3d.js — the deformed net in 3-D with three.js: wires coloured by tension, the initial
// shape faint behind it, fixed points marked, orbit (drag or arrow keys) and zoom (wheel).
// Deflections of millimetres would leave the deformed net on top of the initial one, so
// they may be drawn magnified (initial + scale × (nodes_m − initial_nodes_m)); colours
// and the colour bar stay those of the true result.
// Axes: three's x = x2 (across), y = x3 (normal to the slope), z = x1 (down the slope),
// so the default camera stands below the net looking up the slope.

import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { colour, colourBar, imageOf, range, uniform } from './util.js';

let view = null;

function toVec(p) {
  return [p[1], p[2], p[0]];
}

/** Node positions as drawn: the initial shape plus the deflection times scale. */
function shown(net, scale) {
  const initial = net.initial_nodes_m || net.nodes_m;
  return net.nodes_m.map((p, j) => p.map((x, k) => initial[j][k] + scale * (x - initial[j][k])));
}

function wireEnds(pos, nodes, net) {
  net.wires.forEach(([a, b], k) => {
    pos.set(toVec(nodes[a]), 6 * k);
    pos.set(toVec(imageOf(net, k, nodes[b])), 6 * k + 3);
  });
}

function lines(nodes, net, colours, opacity) {
  const pos = new Float32Array(net.wires.length * 6);
  wireEnds(pos, nodes, net);
  const geo = new THREE.BufferGeometry();
  geo.setAttribute('position', new THREE.BufferAttribute(pos, 3));
  let mat;
  if (colours) {
    geo.setAttribute('color', new THREE.BufferAttribute(colours, 3));
    mat = new THREE.LineBasicMaterial({ vertexColors: true });
  } else {
    mat = new THREE.LineBasicMaterial({ color: 0x8a94a6, transparent: true, opacity });
  }
  return new THREE.LineSegments(geo, mat);
}

function dispose() {
  if (!view) return;
  view.controls.dispose();
  view.scene.traverse((o) => {
    if (o.geometry) o.geometry.dispose();
    if (o.material) o.material.dispose();
  });
  view.renderer.dispose();
  view.ro.disconnect();
  view.canvas.removeEventListener('keydown', view.onKey);
  view = null;
}

/**
 * Draw result.net into the canvas, deflections magnified by scale (1 = true scale); the
 * colour bar goes into bar (tension in kN).
 */
export function drawNet(canvas, bar, net, scale = 1) {
  dispose();
  const renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  renderer.setClearColor(0xffffff, 1);
  const scene = new THREE.Scene();

  const [tlo, thi] = range(net.tension_n);
  const same = uniform(net.tension_n);
  const cols = new Float32Array(net.wires.length * 6);
  net.wires.forEach((_, k) => {
    const c = colour(same ? 0.5 : (net.tension_n[k] - tlo) / (thi - tlo)).map((x) => x / 255);
    cols.set(c, 6 * k);
    cols.set(c, 6 * k + 3);
  });
  const initial = net.initial_nodes_m || net.nodes_m;
  const nodes = shown(net, scale);
  scene.add(lines(initial, net, null, 0.35));
  const deformed = lines(nodes, net, cols);
  scene.add(deformed);

  const box = new THREE.Box3();
  for (const p of nodes.concat(initial)) box.expandByPoint(new THREE.Vector3(...toVec(p)));
  const size = box.getSize(new THREE.Vector3());
  const centre = box.getCenter(new THREE.Vector3());
  const span = Math.max(size.x, size.y, size.z, 1e-3);

  // Fixed points (they do not move whatever the scale): small red spheres, sized to the net.
  const sphere = new THREE.SphereGeometry(span * 0.012, 12, 8);
  const red = new THREE.MeshBasicMaterial({ color: 0xd62728 });
  for (const i of net.fixed || []) {
    const m = new THREE.Mesh(sphere, red);
    m.position.set(...toVec(net.nodes_m[i]));
    scene.add(m);
  }
  // The ground (x3 = 0) as a faint grid under the net.
  const grid = new THREE.GridHelper(span * 1.4, 14, 0xc8ced8, 0xe3e7ee);
  grid.position.set(centre.x, 0, centre.z);
  scene.add(grid);

  const camera = new THREE.PerspectiveCamera(40, 1, span * 0.01, span * 50);
  camera.position.set(centre.x - span * 0.35, centre.y + span * 0.45, centre.z + span * 1.25);
  const controls = new OrbitControls(camera, canvas);
  controls.target.copy(centre);
  controls.listenToKeyEvents(canvas);
  controls.keyRotateSpeed = 2;
  controls.update();
  controls.saveState();

  const render = () => renderer.render(scene, camera);
  const resize = () => {
    const w = Math.max(200, canvas.parentElement.clientWidth);
    const h = Math.round(Math.min(480, Math.max(240, w * 0.6)));
    renderer.setSize(w, h);
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
    render();
  };
  controls.addEventListener('change', render);
  // OrbitControls has no keyboard zoom: + and - dolly towards and away from the target.
  const onKey = (ev) => {
    const f = ev.key === '+' || ev.key === '=' ? 0.85 : ev.key === '-' || ev.key === '_' ? 1 / 0.85 : 0;
    if (!f) return;
    ev.preventDefault();
    camera.position.sub(controls.target).multiplyScalar(f).add(controls.target);
    controls.update();
  };
  canvas.addEventListener('keydown', onKey);
  const ro = new ResizeObserver(resize);
  ro.observe(canvas.parentElement);
  view = { renderer, scene, camera, controls, ro, canvas, onKey, net, deformed, render };
  resize();
  colourBar(bar, tlo / 1000, thi / 1000, 'kN', 'Wire tension', same);
}

/** Redraw the deformed net with deflections magnified by scale, the camera where it is. */
export function setDeflectionScale(scale) {
  if (!view) return;
  const nodes = shown(view.net, scale);
  const pos = view.deformed.geometry.getAttribute('position');
  wireEnds(pos.array, nodes, view.net);
  pos.needsUpdate = true;
  view.deformed.geometry.computeBoundingSphere();
  view.render();
}

/** Put the camera back where drawNet left it. */
export function resetView() {
  if (view) view.controls.reset();
}
