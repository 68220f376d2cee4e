// The 3D view: three.js instanced meshes filled from the Playground's
// buffers every frame (Float32Array views over wasm memory at the
// `*_ptr()` addresses, rebuilt each frame since memory growth detaches old
// views).

import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { Playground } from './pkg/fmaac_web.js';

// Colours of the paper's Fig. 8.
const COLOURS = {
  building: 0x8a8f98, small: 0x2f6fe4, big: 0xd9363e, smallPad: 0x37b24d, bigPad: 0xf783ac,
  hub: 0x1c7ed6, uav: 0xf1f3f5, uavSmall: 0x74c0fc, uavBig: 0xff8787, ground: 0x2b3138,
};
const MAX_CARGO = 256;
// The height up to which the view keeps the map's corners in frame (m):
// about where UAVs fly.
const FLIGHT_TOP = 3;

// A 3D view of one playground in `container`. Views made with the same
// `camera` look from the same place: side-by-side panes stay in sync.
export function makeScene(container, camera = null) {
  let renderer;
  try {
    renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  } catch (e) {
    const note = document.createElement('p');
    note.className = 'notice';
    note.textContent = 'WebGL is not available in this browser: the simulation runs, but cannot be drawn.';
    container.append(note);
    return null;
  }
  renderer.setPixelRatio(Math.min(window.devicePixelRatio, 2));
  container.append(renderer.domElement);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0x161b22);
  const shared = camera !== null;
  if (!shared) {
    camera = new THREE.PerspectiveCamera(50, 1, 0.1, 200);
    camera.position.set(11, 13, 15);
  }
  const controls = new OrbitControls(camera, renderer.domElement);
  controls.target.set(0, 1, 0);
  controls.update();
  scene.add(new THREE.HemisphereLight(0xffffff, 0x334455, 1.6));
  const sun = new THREE.DirectionalLight(0xffffff, 1.4);
  sun.position.set(5, 12, 7);
  scene.add(sun);

  const box = new THREE.BoxGeometry(1, 1, 1);
  const pad = new THREE.PlaneGeometry(1, 1).rotateX(-Math.PI / 2);
  const mat = (color, extra = {}) => new THREE.MeshLambertMaterial({ color, ...extra });
  const instanced = (geometry, material, count) => {
    const mesh = new THREE.InstancedMesh(geometry, material, count);
    mesh.instanceMatrix.setUsage(THREE.DynamicDrawUsage);
    mesh.count = 0;
    scene.add(mesh);
    return mesh;
  };
  const uavGeometry = new THREE.SphereGeometry(0.42, 20, 12);
  const meshes = {
    buildings: instanced(box, mat(COLOURS.building), 512),
    smallCargo: instanced(box, mat(COLOURS.small), MAX_CARGO),
    bigCargo: instanced(box, mat(COLOURS.big), MAX_CARGO),
    smallPads: instanced(pad, mat(COLOURS.smallPad), MAX_CARGO),
    bigPads: instanced(pad, mat(COLOURS.bigPad), MAX_CARGO),
    hubs: instanced(pad, mat(COLOURS.hub), 2),
    uavs: instanced(uavGeometry, mat(0xffffff, { transparent: true, opacity: 0.92 }), 64),
  };
  meshes.uavs.instanceColor = new THREE.InstancedBufferAttribute(new Float32Array(64 * 3), 3);
  const rayLines = new THREE.LineSegments(
    new THREE.BufferGeometry(),
    new THREE.LineBasicMaterial({ vertexColors: true, transparent: true, opacity: 0.7 }),
  );
  rayLines.geometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(64 * 9 * 6), 3));
  rayLines.geometry.setAttribute('color', new THREE.BufferAttribute(new Float32Array(64 * 9 * 6), 3));
  scene.add(rayLines);
  const ground = new THREE.Mesh(pad, mat(COLOURS.ground));
  scene.add(ground);
  let grid = null;

  // The map's corners on the ground and at the height UAVs fly, where
  // `setMap` puts them.
  let corners = [];
  // The largest |x| or |y| of the map's corners on screen (-1..1 across a
  // pane): under 1 when the whole map is in view.
  function mapExtent() {
    camera.updateMatrixWorld();
    return Math.max(...corners.map((c) => {
      const p = c.clone().project(camera);
      return Math.max(Math.abs(p.x), Math.abs(p.y));
    }));
  }
  // Frames the whole map in the pane: the camera keeps its direction and
  // moves along it until every corner fits with a margin, so a pane half as
  // wide (Compare with) still shows the map's edges.
  function frame() {
    if (shared || corners.length === 0) return;
    const dir = camera.position.clone().sub(controls.target).normalize();
    let [near, far] = [1, 400];
    for (let i = 0; i < 30; i++) {
      const d = (near + far) / 2;
      camera.position.copy(controls.target).addScaledVector(dir, d);
      if (mapExtent() <= 0.92) far = d;
      else near = d;
    }
    camera.position.copy(controls.target).addScaledVector(dir, far);
    controls.update();
  }

  // The camera's aspect follows the first pane; panes have equal sizes.
  function resize() {
    const { clientWidth: w, clientHeight: h } = container;
    renderer.setSize(w, h, false);
    if (!shared) {
      camera.aspect = w / Math.max(h, 1);
      camera.updateProjectionMatrix();
      frame();
    }
  }
  window.addEventListener('resize', resize);
  new ResizeObserver(resize).observe(container);
  resize();

  function setMap(size) {
    ground.scale.set(size, 1, size);
    // Cell centres sit at integer coordinates from -floor(size/2).
    const offset = -Math.floor(size / 2) - 0.5 + size / 2;
    ground.position.set(offset, -0.001, offset);
    if (grid) scene.remove(grid);
    grid = new THREE.GridHelper(size, size, 0x3b4450, 0x3b4450);
    grid.position.set(offset, 0.002, offset);
    scene.add(grid);
    corners = [];
    for (const x of [-1, 1]) {
      for (const z of [-1, 1]) {
        for (const y of [0, FLIGHT_TOP]) corners.push(new THREE.Vector3(offset + (x * size) / 2, y, offset + (z * size) / 2));
      }
    }
    controls.target.set(offset, 1, offset);
    controls.update();
    frame();
  }

  return { renderer, scene, camera, controls, meshes, rayLines, setMap, resize, mapExtent };
}

// ---------------------------------------------------------------- frame copy

const m4 = new THREE.Matrix4();
const q = new THREE.Quaternion();
const colour = new THREE.Color();

function place(mesh, i, x, y, z, sx, sy, sz) {
  m4.compose(new THREE.Vector3(x, y, z), q, new THREE.Vector3(sx, sy, sz));
  mesh.setMatrixAt(i, m4);
}

// Copies `pg`'s buffers into `view`'s meshes; `selected` is highlighted.
export function copyFrame(view, pg, memory, { selected = -1, showRays = false } = {}) {
  const f32 = (ptr, len) => new Float32Array(memory.buffer, ptr, len);
  const { meshes } = view;
  const n = pg.num_agents();
  const us = Playground.uav_stride();
  const uavs = f32(pg.uav_ptr(), n * us);
  meshes.uavs.count = n;
  for (let i = 0; i < n; i++) {
    const o = i * us;
    place(meshes.uavs, i, uavs[o], uavs[o + 1], uavs[o + 2], 1, 0.45, 1);
    const held = uavs[o + 6];
    colour.setHex(held === 1 ? COLOURS.uavSmall : held === 2 ? COLOURS.uavBig : COLOURS.uav);
    if (i === selected) colour.setHex(0xffd43b);
    meshes.uavs.setColorAt(i, colour);
  }
  const nc = Math.min(pg.num_cargo(), MAX_CARGO);
  const cs = Playground.cargo_stride();
  const cargo = f32(pg.cargo_ptr(), nc * cs);
  let small = 0, big = 0, smallPads = 0, bigPads = 0;
  for (let i = 0; i < nc; i++) {
    const o = i * cs;
    const isBig = cargo[o + 3] === 1;
    const side = isBig ? 1.0 : 0.5;
    place(isBig ? meshes.bigCargo : meshes.smallCargo, isBig ? big++ : small++, cargo[o], cargo[o + 1], cargo[o + 2],
      side, side, side);
    // A cargo's destination pad shows once someone holds it.
    if (cargo[o + 4] > 0) {
      const p = isBig ? 1.4 : 0.7;
      place(isBig ? meshes.bigPads : meshes.smallPads, isBig ? bigPads++ : smallPads++, cargo[o + 5], 0.004,
        cargo[o + 6], p, 1, p);
    }
  }
  Object.assign(meshes.smallCargo, { count: small });
  Object.assign(meshes.bigCargo, { count: big });
  Object.assign(meshes.smallPads, { count: smallPads });
  Object.assign(meshes.bigPads, { count: bigPads });
  const hubs = f32(pg.hub_ptr(), 6);
  meshes.hubs.count = 2;
  place(meshes.hubs, 0, hubs[0], 0.003, hubs[1], hubs[4], 1, hubs[4]);
  place(meshes.hubs, 1, hubs[2], 0.003, hubs[3], hubs[5], 1, hubs[5]);
  const nb = Math.min(pg.num_buildings(), 512);
  const bs = Playground.building_stride();
  const b = f32(pg.building_ptr(), nb * bs);
  meshes.buildings.count = nb;
  for (let i = 0; i < nb; i++) {
    const o = i * bs;
    // Buildings may reach below the floor; draw only what stands above it.
    const lo = Math.max(b[o + 1], 0);
    place(meshes.buildings, i, (b[o] + b[o + 3]) / 2, (lo + b[o + 4]) / 2, (b[o + 2] + b[o + 5]) / 2,
      b[o + 3] - b[o], b[o + 4] - lo, b[o + 5] - b[o + 2]);
  }
  for (const mesh of Object.values(meshes)) {
    mesh.instanceMatrix.needsUpdate = true;
    if (mesh.instanceColor) mesh.instanceColor.needsUpdate = true;
  }
  copyRays(view, pg, uavs, us, n, f32, showRays);
}

const RAY_DIRS = [[0, 1], [Math.SQRT1_2, Math.SQRT1_2], [-Math.SQRT1_2, Math.SQRT1_2], [1, 0], [-1, 0],
  [Math.SQRT1_2, -Math.SQRT1_2], [-Math.SQRT1_2, -Math.SQRT1_2], [0, -1], [0, -1]];

function copyRays(view, pg, uavs, us, n, f32, showRays) {
  const geo = view.rayLines.geometry;
  view.rayLines.visible = showRays;
  if (!showRays) return;
  const rays = f32(pg.ray_ptr(), n * Playground.ray_stride());
  const pos = geo.attributes.position.array;
  const col = geo.attributes.color.array;
  for (let i = 0; i < n; i++) {
    const [x, y, z] = [uavs[i * us], uavs[i * us + 1], uavs[i * us + 2]];
    for (let r = 0; r < 9; r++) {
      const d = rays[i * 18 + r];
      const kind = rays[i * 18 + 9 + r];
      const k = (i * 9 + r) * 6;
      pos.set([x, y, z, x + RAY_DIRS[r][0] * d, y, z + RAY_DIRS[r][1] * d], k);
      colour.setHex(kind === 1 ? 0xff922b : kind === 2 ? 0xffd43b : 0x5c7cfa);
      col.set([colour.r, colour.g, colour.b, colour.r, colour.g, colour.b], k);
    }
  }
  geo.setDrawRange(0, n * 18);
  geo.attributes.position.needsUpdate = true;
  geo.attributes.color.needsUpdate = true;
}
