// The playground page: Rust (wasm) owns the simulation, this file owns the
// frame. Each frame: step the Playground, build Float32Array views over wasm
// memory at its buffer addresses (memory growth detaches old views, so they
// are rebuilt every frame), copy them into three.js instanced meshes, render.

import init, { Playground } from './pkg/fmaac_web.js';
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { BUILT_IN, WORLD, check, formatHash, knobOfConfigError, parseHash } from './knobs.js';

const ACTIONS = ['hover', '+z fwd', '-z back', '+x right', '-x left', 'up', 'down'];
// Colours of the paper's Fig. 8.
const COLOURS = {
  building: 0x8a8f98, small: 0x2f6fe4, big: 0xd9363e, smallPad: 0x37b24d, bigPad: 0xf783ac,
  hub: 0x1c7ed6, uav: 0xf1f3f5, uavSmall: 0x74c0fc, uavBig: 0xff8787, ground: 0x2b3138,
};
const MAX_CARGO = 256;

const $ = (id) => document.getElementById(id);
const state = { paused: false, stepOnce: false, showRays: false, selected: -1, history: [], frameMs: 0, stepMs: 0,
  renderMs: 0, frames: 0 };

// What the page has to say, by source: the knobs' own errors (one per
// knob, until it is mended), what a link got wrong (until the next change),
// and the last other error.
const messages = { knobs: new Map(), link: [], other: '' };

function showMessages() {
  const all = [...messages.knobs.values(), ...messages.link, messages.other].filter(Boolean);
  $('error').textContent = all.join('\n');
}

function showError(message) {
  messages.other = message ? String(message) : '';
  showMessages();
}

const knobInput = (knob) => $('world').elements[knob.field];

function markKnob(knob, message) {
  const input = knobInput(knob);
  if (message) messages.knobs.set(knob.field, message);
  else messages.knobs.delete(knob.field);
  input.classList.toggle('invalid', Boolean(message));
  input.setAttribute('aria-invalid', message ? 'true' : 'false');
}

// The world the form asks for. A knob whose text is not valid is marked
// and keeps its last applied value (`applied`), so the other knobs still
// work while it is being mended.
function worldConfig(applied) {
  const cfg = {};
  let seed = applied.seed;
  for (const knob of WORLD) {
    const r = check(knob, knobInput(knob).value);
    markKnob(knob, r.error);
    const value = r.error ? applied[knob.field] : r.value;
    if (knob.field === 'seed') seed = value;
    else cfg[knob.field] = value;
  }
  return { cfg, seed };
}

// ---------------------------------------------------------------- scene

function makeScene() {
  let renderer;
  try {
    renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  } catch (e) {
    const note = document.createElement('p');
    note.className = 'notice';
    note.textContent = 'WebGL is not available in this browser: the simulation runs, but cannot be drawn.';
    $('view').append(note);
    return null;
  }
  renderer.setPixelRatio(Math.min(window.devicePixelRatio, 2));
  $('view').append(renderer.domElement);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0x161b22);
  const camera = new THREE.PerspectiveCamera(50, 1, 0.1, 200);
  camera.position.set(11, 13, 15);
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

  function resize() {
    const { clientWidth: w, clientHeight: h } = $('view');
    renderer.setSize(w, h, false);
    camera.aspect = w / Math.max(h, 1);
    camera.updateProjectionMatrix();
  }
  window.addEventListener('resize', resize);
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
  }

  return { renderer, scene, camera, meshes, rayLines, setMap };
}

// ---------------------------------------------------------------- frame copy

const m4 = new THREE.Matrix4();
const q = new THREE.Quaternion();
const colour = new THREE.Color();

function place(mesh, i, x, y, z, sx, sy, sz) {
  m4.compose(new THREE.Vector3(x, y, z), q, new THREE.Vector3(sx, sy, sz));
  mesh.setMatrixAt(i, m4);
}

function copyFrame(view, pg, memory) {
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
    if (i === state.selected) colour.setHex(0xffd43b);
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
  copyRays(view, pg, uavs, us, n, f32);
}

const RAY_DIRS = [[0, 1], [Math.SQRT1_2, Math.SQRT1_2], [-Math.SQRT1_2, Math.SQRT1_2], [1, 0], [-1, 0],
  [Math.SQRT1_2, -Math.SQRT1_2], [-Math.SQRT1_2, -Math.SQRT1_2], [0, -1], [0, -1]];

function copyRays(view, pg, uavs, us, n, f32) {
  const geo = view.rayLines.geometry;
  view.rayLines.visible = state.showRays;
  if (!state.showRays) return;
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

// ---------------------------------------------------------------- panel

function showStats(pg) {
  const s = pg.stats();
  $('stat-uavs').textContent = pg.num_agents();
  $('stat-small').textContent = s.small;
  $('stat-big').textContent = s.big;
  $('stat-score').textContent = s.score.toFixed(1);
  $('stat-movement').textContent = `${s.movement.toFixed(0)} m`;
  $('stat-collisions').textContent = s.collisions;
  $('stat-efficiency').textContent = s.score_per_1000m.toFixed(2);
  $('stat-steps').textContent = `${s.steps} (episode ${s.episode})`;
  $('stat-frame').textContent = `${state.frameMs.toFixed(1)} ms`;
  const last = state.history[state.history.length - 1];
  if (!last || last.episode !== s.episode || s.steps - last.steps >= 25) {
    if (last && last.episode !== s.episode) state.history = [];
    state.history.push({ steps: s.steps, score: s.score, episode: s.episode });
    drawChart();
  }
  s.free();
}

function drawChart() {
  const c = $('chart');
  const ctx = c.getContext('2d');
  ctx.clearRect(0, 0, c.width, c.height);
  const h = state.history;
  if (h.length < 2) return;
  const maxStep = Math.max(...h.map((p) => p.steps), 1);
  const maxScore = Math.max(...h.map((p) => p.score), 1);
  ctx.strokeStyle = '#4da3ff';
  ctx.lineWidth = 2;
  ctx.beginPath();
  h.forEach((p, i) => {
    const x = (p.steps / maxStep) * (c.width - 8) + 4;
    const y = c.height - 4 - (p.score / maxScore) * (c.height - 18);
    if (i === 0) ctx.moveTo(x, y); else ctx.lineTo(x, y);
  });
  ctx.stroke();
  ctx.fillStyle = '#9aa4b2';
  ctx.font = '11px system-ui';
  ctx.fillText(`Score ${h[h.length - 1].score.toFixed(1)} at step ${h[h.length - 1].steps}`, 6, 13);
}

function showProbs(pg, memory) {
  const i = state.selected;
  if (i < 0 || i >= pg.num_agents()) {
    $('probs').replaceChildren();
    return;
  }
  const p = new Float32Array(memory.buffer, pg.probs_ptr(), pg.num_agents() * 7).slice(i * 7, i * 7 + 7);
  const chosen = pg.actions()[i];
  $('selected').textContent = `UAV ${i}: next action "${ACTIONS[chosen]}"`;
  $('probs').replaceChildren(...ACTIONS.map((name, a) => {
    const row = document.createElement('div');
    row.className = 'bar' + (a === chosen ? ' chosen' : '');
    const fill = document.createElement('div');
    fill.className = 'fill';
    fill.style.width = `${(p[a] * 100).toFixed(1)}%`;
    const holder = document.createElement('div');
    holder.append(fill);
    const label = document.createElement('span');
    label.textContent = name;
    const value = document.createElement('span');
    value.textContent = p[a].toFixed(2);
    row.append(label, holder, value);
    return row;
  }));
}

// Keys of a hand-flown UAV, and the action (index) each asks for.
const KEYS = { w: 1, arrowup: 1, s: 2, arrowdown: 2, d: 3, arrowright: 3, a: 4, arrowleft: 4, e: 5, q: 6 };

// The selected UAV's events in words, newest first.
function describe(e) {
  switch (e.type) {
    case 'collision': return e.with.Uav !== undefined ? `hit UAV ${e.with.Uav}` : 'hit a building';
    case 'small_picked_up': return 'picked up small cargo';
    case 'big_first_holder': return 'holds big cargo, waits for a partner';
    case 'big_paired': return `carries big cargo with UAV ${e.first === state.selected ? e.second : e.first}`;
    case 'small_delivered': return 'delivered small cargo';
    case 'big_delivered': return 'delivered big cargo';
    case 'lone_drop': return 'strayed from its big cargo and dropped it';
    case 'pair_drop': return 'the pair separated and dropped its big cargo';
    default: return e.type;
  }
}

function showEvents(pg) {
  const i = state.selected;
  if (i < 0 || i >= pg.num_agents()) {
    $('events').replaceChildren();
    $('uav-return').textContent = '';
    return;
  }
  // A rebuild with fewer UAVs may have ended the hand flight.
  if ($('pilot').checked && pg.pilot() < 0) $('pilot').checked = false;
  $('uav-return').textContent = `UAV ${i}'s return this episode: ${pg.uav_return(i).toFixed(1)}`
    + (pg.pilot() === i ? ' (flown by you)' : '');
  const log = pg.event_log();
  if (log === state.logText) return;
  state.logText = log;
  $('events').replaceChildren(...JSON.parse(log).reverse().slice(0, 30).map((l) => {
    const li = document.createElement('li');
    const sign = l.reward >= 0 ? '+' : '';
    li.textContent = `step ${l.step}: ${describe(l.event)} (${sign}${l.reward.toFixed(1)})`;
    if (l.reward < 0) li.className = 'bad';
    return li;
  }));
}

// What the selected UAV senses: its observation, float by float, as the
// policy reads it, grouped by sensor (ray-cast, INS, RADAR). The rows are
// built once per UAV count and sensor layout and updated every frame.
const senses = { key: '', rows: [], scale: [] };

function buildSenses(pg) {
  const names = pg.obs_names();
  const spans = pg.sensor_spans();
  const bounds = pg.obs_bounds();
  const d = names.length;
  // A bar is full at the float's largest magnitude; unbounded floats
  // (velocities in world units) at 1.
  senses.scale = names.map((_, i) => {
    const m = Math.max(Math.abs(bounds[i]), Math.abs(bounds[d + i]));
    return Number.isFinite(m) && m > 0 ? m : 1;
  });
  senses.rows = [];
  const groups = [['Ray-cast', spans[0], spans[1]], ['INS', spans[2], spans[3]], ['RADAR', spans[4], spans[5]]];
  $('senses').replaceChildren(...groups.map(([title, start, len]) => {
    const group = document.createElement('details');
    group.open = true;
    const summary = document.createElement('summary');
    summary.textContent = `${title} (${len})`;
    group.append(summary);
    for (let i = start; i < start + len; i++) {
      const row = document.createElement('div');
      row.className = 'sense';
      row.dataset.index = String(i);
      const label = document.createElement('span');
      label.textContent = names[i];
      const holder = document.createElement('div');
      const fill = document.createElement('div');
      fill.className = 'fill';
      holder.append(fill);
      const value = document.createElement('span');
      row.append(label, holder, value);
      group.append(row);
      senses.rows.push({ row, fill, value });
    }
    return group;
  }));
}

function showSenses(pg, memory) {
  const i = state.selected;
  if (i < 0 || i >= pg.num_agents()) {
    if (senses.key) $('senses').replaceChildren();
    senses.key = '';
    return;
  }
  const d = pg.obs_dim();
  const key = `${pg.num_agents()}/${d}/${pg.map_size()}/${pg.policy_name()}`;
  if (key !== senses.key) {
    buildSenses(pg);
    senses.key = key;
  }
  const obs = new Float32Array(memory.buffer, pg.observations_ptr(), pg.num_agents() * d).subarray(i * d, i * d + d);
  senses.rows.forEach(({ row, fill, value }, k) => {
    const v = obs[k];
    row.dataset.value = String(v);
    fill.style.width = `${Math.min(Math.abs(v) / senses.scale[k], 1) * 100}%`;
    fill.classList.toggle('neg', v < 0);
    value.textContent = v.toFixed(2);
  });
}

// Per-episode results of a fast-forward: three rows of bars (Score, big
// cargo, collisions), each scaled to its own largest value.
function drawEpisodes(episodes) {
  const c = $('ff-chart');
  const ctx = c.getContext('2d');
  ctx.clearRect(0, 0, c.width, c.height);
  const rows = [['Score', 'score', '#4da3ff'], ['big', 'big', '#d9363e'], ['collisions', 'collisions', '#ffa94d']];
  const h = c.height / rows.length;
  ctx.font = '10px system-ui';
  rows.forEach(([name, key, colour], r) => {
    const top = r * h;
    const max = Math.max(1, ...episodes.map((e) => e[key]));
    const w = (c.width - 70) / Math.max(episodes.length, 1);
    ctx.fillStyle = colour;
    episodes.forEach((e, i) => {
      const bar = (e[key] / max) * (h - 14);
      ctx.fillRect(66 + i * w, top + h - 4 - bar, Math.max(w - 1, 1), bar);
    });
    ctx.fillStyle = '#9aa4b2';
    ctx.fillText(`${name} (max ${Number.isInteger(max) ? max : max.toFixed(1)})`, 2, top + h / 2 + 3);
  });
}

// ---------------------------------------------------------------- main

async function main() {
  const wasm = await init();
  const memory = wasm.memory;
  // The link first: its valid values fill the knobs, the rest is reported
  // and left at the defaults.
  const link = parseHash(location.hash);
  messages.link = link.problems;
  for (const knob of WORLD) {
    knobInput(knob).value = String(link.values[knob.key] ?? knob.def);
  }
  if (link.values.speed !== undefined) $('speed').value = String(link.values.speed);
  $('speed-out').textContent = $('speed').value;
  $('sample').checked = link.values.sample === 1;
  $('rays').checked = link.values.rays === 1;
  state.showRays = $('rays').checked;
  const applied = Object.fromEntries(WORLD.map((k) => [k.field, k.def]));
  const { cfg, seed } = worldConfig(applied);
  const pg = new Playground(JSON.stringify(cfg), seed);
  Object.assign(applied, cfg, { seed });
  pg.set_sampling($('sample').checked);
  const view = makeScene();
  if (view) view.setMap(pg.map_size());

  // The link of what runs now: the applied world (not a knob's invalid
  // text), the run knobs, and the policy when a link can name it (a
  // bundled file or a built-in one; a file from disk cannot travel).
  const linkPolicy = () => {
    const name = pg.policy_name();
    if (name === 'file') return state.bundledFile ?? undefined;
    return Object.keys(BUILT_IN).find((k) => BUILT_IN[k] === name);
  };
  const updateLink = () => {
    const values = Object.fromEntries(WORLD.map((k) => [k.key, applied[k.field]]));
    Object.assign(values, { speed: Number($('speed').value), sample: $('sample').checked ? 1 : 0,
      rays: $('rays').checked ? 1 : 0, policy: linkPolicy() });
    const hash = formatHash(values);
    state.hash = hash;
    history.replaceState(null, '', hash);
    $('link').value = location.href;
  };
  // A hash typed into the address bar (not one this page wrote) is a new
  // link: open it.
  window.addEventListener('hashchange', () => { if (location.hash !== state.hash) location.reload(); });

  const applyWorld = () => {
    messages.link = [];
    const { cfg: next, seed: s } = worldConfig(applied);
    // Only a mistake in a knob: the running scene goes on as it was.
    const same = WORLD.every((k) => (k.field === 'seed' ? s : next[k.field]) === applied[k.field]);
    if (same && messages.knobs.size > 0) {
      showMessages();
      return;
    }
    try {
      pg.configure(JSON.stringify(next));
      pg.reset(s);
      Object.assign(applied, next, { seed: s });
      state.history = [];
      if (view) view.setMap(pg.map_size());
      showError('');
    } catch (e) {
      // The environment's own checks (e.g. more buildings than the map
      // holds) name a field: say it with the knob's label and mark it.
      const about = knobOfConfigError(e.message ?? e);
      if (about) {
        markKnob(about.knob, `${about.message}; the scene keeps its last valid settings`);
        showError('');
      } else {
        showError(e.message ?? e);
      }
    }
    updateLink();
  };
  $('world').addEventListener('submit', (e) => { e.preventDefault(); applyWorld(); });
  $('world').addEventListener('change', applyWorld);
  $('policy').addEventListener('change', () => {
    try {
      pg.set_policy($('policy').value);
      if ($('policy').value !== 'file') {
        state.bundledFile = undefined;
        $('bundled').value = '';
      }
      state.history = [];
      showError('');
    } catch (e) {
      showError(e.message ?? e);
      $('policy').value = pg.policy_name();
    }
    updateLink();
  });
  const loadBytes = (bytes, name, bundled = false) => {
    try {
      const info = JSON.parse(pg.load_policy(bytes));
      // Kept for the fast-forward worker, which loads its own copy.
      state.policyBytes = bytes;
      $('policy').querySelector('option[value=file]').disabled = false;
      $('policy').value = 'file';
      const evalText = info.eval ? `, eval Score ${info.eval.score_mean.toFixed(1)}` : '';
      const actorsText = info.actors === 1 ? '1 shared actor' : `${info.actors} actors`;
      const periodText = info.decision_period > 1 ? `, decides every ${info.decision_period} steps` : '';
      $('policy-info').textContent =
        `${name}: ${info.algorithm}, ${actorsText}, ${info.episodes} training episodes${periodText}${evalText}`;
      state.bundledFile = bundled ? name : undefined;
      if (!bundled) $('bundled').value = '';
      state.history = [];
      showError('');
      return true;
    } catch (e) {
      showError(`Could not load ${name}: ${e.message ?? e}`);
      return false;
    } finally {
      updateLink();
    }
  };
  $('policy-file').addEventListener('change', async () => {
    const file = $('policy-file').files[0];
    if (file) loadBytes(new Uint8Array(await file.arrayBuffer()), file.name);
  });
  const loadBundled = async (file) => {
    const r = await fetch(`policies/${file}`);
    if (r.ok) return loadBytes(new Uint8Array(await r.arrayBuffer()), file, true);
    showError(`Could not fetch ${file}: HTTP ${r.status}`);
    return false;
  };
  // policies/index.json lists the bundled policy files; the one marked
  // `default` (the trained F-MAAC policy) drives the UAVs from the start,
  // unless the link names a policy: `planner`, `random` or a bundled file.
  const startPolicy = async () => {
    const list = await fetch('policies/index.json').then((r) => (r.ok ? r.json() : [])).catch(() => []);
    const files = Array.isArray(list) ? list : [];
    if (files.length > 0) {
      $('bundled').replaceChildren(new Option('(choose)', ''), ...files.map((p) => new Option(p.label, p.file)));
    }
    const wanted = link.values.policy;
    if (wanted && BUILT_IN[wanted]) {
      pg.set_policy(BUILT_IN[wanted]);
      $('policy').value = BUILT_IN[wanted];
      $('bundled').value = '';
      return;
    }
    if (wanted && files.some((p) => p.file === wanted)) {
      $('bundled').value = wanted;
      if (await loadBundled(wanted)) return;
    } else if (wanted) {
      const names = ['planner', 'random', ...files.map((p) => p.file)].join(', ');
      messages.link.push(`policy "${wanted}" in the link is none of ${names}; using the default policy`);
      showMessages();
    }
    const first = files.find((p) => p.default);
    if (first) {
      $('bundled').value = first.file;
      await loadBundled(first.file);
    }
  };
  startPolicy().finally(() => {
    updateLink();
    document.body.dataset.policyReady = 'true';
  });
  $('bundled').addEventListener('change', async () => {
    const file = $('bundled').value;
    if (file) await loadBundled(file);
  });
  $('sample').addEventListener('change', () => { pg.set_sampling($('sample').checked); updateLink(); });
  $('pause').addEventListener('click', () => {
    state.paused = !state.paused;
    $('pause').textContent = state.paused ? 'Play' : 'Pause';
  });
  $('step').addEventListener('click', () => { state.stepOnce = true; });
  $('reset').addEventListener('click', () => { pg.reset(applied.seed); state.history = []; });
  $('speed').addEventListener('input', () => { $('speed-out').textContent = $('speed').value; updateLink(); });
  $('rays').addEventListener('change', () => { state.showRays = $('rays').checked; updateLink(); });
  // Fast-forward in a Web Worker running the same wasm: the page keeps its
  // frame rate while whole episodes play.
  let worker = null;
  const fastForward = () => {
    const episodes = check({ label: 'Episodes', min: 1, max: 1000 }, $('ff-episodes').value);
    if (episodes.error) {
      $('ff-summary').textContent = episodes.error;
      return;
    }
    const config = Object.fromEntries(WORLD.filter((k) => k.field !== 'seed').map((k) => [k.field, applied[k.field]]));
    const policy = pg.policy_name();
    worker?.terminate();
    worker = new Worker(new URL('./worker.js', import.meta.url), { type: 'module' });
    const results = [];
    state.fastForward = results;
    $('ff-run').disabled = true;
    $('ff-cancel').disabled = false;
    $('ff-progress').value = 0;
    $('ff-summary').textContent = `running ${episodes.value} episodes of ${config.episode_len} steps...`;
    drawEpisodes([]);
    const finish = (text) => {
      $('ff-run').disabled = false;
      $('ff-cancel').disabled = true;
      $('ff-summary').textContent = text;
      worker?.terminate();
      worker = null;
      document.body.dataset.fastForward = 'done';
    };
    worker.onmessage = ({ data }) => {
      if (data.progress) $('ff-progress').value = data.progress.steps / data.progress.total;
      if (data.episode) {
        results.push(data.episode);
        drawEpisodes(results);
      }
      if (data.error) finish(`fast-forward failed: ${data.error}`);
      if (data.done) {
        const n = results.length;
        const mean = (key) => (n ? results.reduce((a, e) => a + e[key], 0) / n : 0);
        finish(`${data.done.cancelled ? 'cancelled after' : 'done:'} ${n} episodes, mean Score `
          + `${mean('score').toFixed(2)}, big ${mean('big').toFixed(2)}, collisions ${mean('collisions').toFixed(1)}`);
      }
    };
    worker.onerror = (e) => finish(`fast-forward failed: ${e.message}`);
    document.body.dataset.fastForward = 'running';
    worker.postMessage({ run: { config, seed: applied.seed, episodes: episodes.value, policy,
      bytes: policy === 'file' ? state.policyBytes : undefined, sample: $('sample').checked } });
  };
  $('ff-run').addEventListener('click', fastForward);
  $('ff-cancel').addEventListener('click', () => worker?.postMessage({ cancel: true }));

  // Selecting a UAV watches its events; the controls go with the selection.
  const select = (i) => {
    state.selected = i;
    pg.watch(i);
    state.logText = '';
    $('pilot').disabled = i < 0;
    if ($('pilot').checked) {
      if (i < 0) {
        $('pilot').checked = false;
        pg.release_controls();
      } else {
        pg.take_controls(i);
      }
    }
  };
  $('pilot').addEventListener('change', () => {
    if ($('pilot').checked && state.selected >= 0) pg.take_controls(state.selected);
    else pg.release_controls();
    $('pilot').blur();
  });
  // The last key still held decides: keys pressed in a knob's field do not fly.
  const held = [];
  const flying = (e) => pg.pilot() >= 0 && !(e.target instanceof HTMLInputElement || e.target instanceof HTMLSelectElement);
  const steer = () => { if (pg.pilot() >= 0) pg.set_pilot_action(held.length ? KEYS[held[held.length - 1]] : 0); };
  window.addEventListener('keydown', (e) => {
    const key = e.key.toLowerCase();
    if (!(key in KEYS) || !flying(e)) return;
    e.preventDefault();
    if (!held.includes(key)) held.push(key);
    steer();
  });
  window.addEventListener('keyup', (e) => {
    const key = e.key.toLowerCase();
    const at = held.indexOf(key);
    if (at >= 0) held.splice(at, 1);
    steer();
  });
  window.addEventListener('blur', () => { held.length = 0; steer(); });
  $('copy-link').addEventListener('click', async () => {
    updateLink();
    $('link').select();
    try {
      await navigator.clipboard.writeText(location.href);
      $('copy-link').textContent = 'Copied';
    } catch {
      // No clipboard (an insecure origin, or denied): the link is selected
      // in the field for a manual copy.
      $('copy-link').textContent = 'Select and copy';
    }
    setTimeout(() => { $('copy-link').textContent = 'Copy link'; }, 1500);
  });
  updateLink();
  showMessages();
  if (view) {
    const ray = new THREE.Raycaster();
    view.renderer.domElement.addEventListener('click', (e) => {
      const r = view.renderer.domElement.getBoundingClientRect();
      const ndc = new THREE.Vector2(((e.clientX - r.left) / r.width) * 2 - 1, -((e.clientY - r.top) / r.height) * 2 + 1);
      ray.setFromCamera(ndc, view.camera);
      const hit = ray.intersectObject(view.meshes.uavs)[0];
      select(hit ? hit.instanceId : -1);
      if (!hit) $('selected').textContent = 'Click a UAV to see its action probabilities and what it senses.';
    });
  }

  const frame = () => {
    const t0 = performance.now();
    const steps = state.paused ? (state.stepOnce ? 1 : 0) : Number($('speed').value);
    state.stepOnce = false;
    if (steps > 0) pg.step(steps);
    const policyError = pg.policy_error();
    if (policyError && policyError !== state.policyError) showError(policyError);
    state.policyError = policyError;
    const t1 = performance.now();
    if (view) {
      copyFrame(view, pg, memory);
      view.renderer.render(view.scene, view.camera);
    }
    const t2 = performance.now();
    showStats(pg);
    showProbs(pg, memory);
    showSenses(pg, memory);
    showEvents(pg);
    const t3 = performance.now();
    const k = state.frames < 30 ? 1 / (state.frames + 1) : 1 / 30;
    state.stepMs += (t1 - t0 - state.stepMs) * k;
    state.renderMs += (t2 - t1 - state.renderMs) * k;
    state.frameMs += (t3 - t0 - state.frameMs) * k;
    state.frames++;
    requestAnimationFrame(frame);
  };
  requestAnimationFrame(frame);

  // A small handle for tests and the curious (window.fmaac in the console).
  window.fmaac = {
    playground: pg,
    // Selects UAV `i` (-1: none) as a click on it would.
    select,
    // The last fast-forward's episodes, as they came in.
    fastForward: () => state.fastForward ?? [],
    timing: () => ({ frameMs: state.frameMs, stepMs: state.stepMs, renderMs: state.renderMs, frames: state.frames }),
    stepsPerSecond: (steps = 500) => {
      const t = performance.now();
      pg.step(steps);
      return (steps * 1000) / (performance.now() - t);
    },
  };
  document.body.dataset.ready = 'true';
}

main().catch((e) => showError(`The playground failed to start: ${e.message ?? e}`));
