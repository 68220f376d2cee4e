// The playground page: Rust (wasm) owns the simulation, this file owns the
// frame. Each frame: step the Playground, build Float32Array views over wasm
// memory at its buffer addresses (memory growth detaches old views, so they
// are rebuilt every frame), copy them into three.js instanced meshes, render.

import init, { Playground } from './pkg/fmaac_web.js';
import * as THREE from 'three';
import { BUILT_IN, WORLD, bundledFile, check, formatHash, knobOfConfigError, parseHash } from './knobs.js';
import { cancelFastForward, startFastForward, warmFastForward } from './fast-forward.js';
import { copyFrame, makeScene } from './scene.js';
import { makeGovernor } from './quality.js';
import { KEYS, showEvents, showProbs, showSenses } from './uav-panel.js';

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
    let score2;
    if (state.second) {
      const s2 = state.second.stats();
      score2 = s2.score;
      s2.free();
    }
    state.history.push({ steps: s.steps, score: s.score, score2, episode: s.episode });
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
  const two = h[h.length - 1].score2 !== undefined;
  const maxStep = Math.max(...h.map((p) => p.steps), 1);
  const maxScore = Math.max(...h.map((p) => Math.max(p.score, p.score2 ?? 0)), 1);
  const line = (key, colour) => {
    ctx.strokeStyle = colour;
    ctx.lineWidth = 2;
    ctx.beginPath();
    h.forEach((p, i) => {
      const x = (p.steps / maxStep) * (c.width - 8) + 4;
      const y = c.height - 4 - ((p[key] ?? 0) / maxScore) * (c.height - 18);
      if (i === 0) ctx.moveTo(x, y); else ctx.lineTo(x, y);
    });
    ctx.stroke();
  };
  line('score', '#4da3ff');
  if (two) line('score2', '#ffa94d');
  ctx.fillStyle = '#9aa4b2';
  ctx.font = '11px system-ui';
  const last = h[h.length - 1];
  const text = two ? `Score ${last.score.toFixed(1)} (left, blue) vs ${last.score2.toFixed(1)} (right, orange)`
    : `Score ${last.score.toFixed(1)}`;
  ctx.fillText(`${text} at step ${last.steps}`, 6, 13);
}

// One pane's overlay: who flies it, Score, big cargo and collisions.
function paneStats(id, label, pg) {
  const s = pg.stats();
  $(id).textContent = `${label}: Score ${s.score.toFixed(1)} · big ${s.big} · collisions ${s.collisions}`;
  s.free();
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
  $('k').value = String(link.values.k ?? 0);
  state.showRays = $('rays').checked;
  const applied = Object.fromEntries(WORLD.map((k) => [k.field, k.def]));
  const { cfg, seed } = worldConfig(applied);
  const pg = new Playground(JSON.stringify(cfg), seed);
  Object.assign(applied, cfg, { seed });
  pg.set_sampling($('sample').checked);
  pg.set_decision_period(Number($('k').value));
  const view = makeScene($('pane-a'));
  if (view) view.setMap(pg.map_size());
  // The second pane: another policy in lockstep on the same world and
  // seeds, seen through the same camera (`state.second`, null when off).
  let view2 = null;
  state.second = null;
  // The applied world as an EnvConfig (the knobs without the seed).
  const envConfig = () => Object.fromEntries(WORLD.filter((k) => k.field !== 'seed').map((k) => [k.field, applied[k.field]]));
  // Both panes start the episode of `applied.seed` again.
  const restart = () => {
    pg.reset(applied.seed);
    state.second?.reset(applied.seed);
    state.history = [];
  };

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
      rays: $('rays').checked ? 1 : 0, k: Number($('k').value), policy: linkPolicy(), policy2: state.second ? $('policy2').value : undefined });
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
      state.second?.configure(JSON.stringify(next));
      Object.assign(applied, next, { seed: s });
      restart();
      if (view) view.setMap(pg.map_size());
      if (view2) view2.setMap(pg.map_size());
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
      restart();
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
      restart();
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
      $('policy2').append(...files.map((p) => new Option(p.label, p.file)));
    }
    state.bundledFiles = files;
    const wanted = link.values.policy;
    if (wanted && BUILT_IN[wanted]) {
      pg.set_policy(BUILT_IN[wanted]);
      $('policy').value = BUILT_IN[wanted];
      $('bundled').value = '';
      return;
    }
    const file = wanted && bundledFile(wanted, files);
    if (file) {
      $('bundled').value = file;
      if (await loadBundled(file)) return;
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
  // The second pane's policy: `planner`, `random`, a bundled file or ''
  // (no second pane). Returns whether it could be set.
  const setSecond = async (name) => {
    try {
      if (!name) {
        state.second?.free();
        state.second = null;
        $('pane-b').hidden = true;
        return true;
      }
      let bytes = null;
      if (!BUILT_IN[name]) {
        const r = await fetch(`policies/${name}`);
        if (!r.ok) throw new Error(`HTTP ${r.status}`);
        bytes = new Uint8Array(await r.arrayBuffer());
      }
      const config = envConfig();
      const next = new Playground(JSON.stringify(config), applied.seed);
      if (bytes) next.load_policy(bytes);
      else next.set_policy(BUILT_IN[name]);
      state.secondBytes = bytes;
      next.set_sampling($('sample').checked);
      next.set_decision_period(Number($('k').value));
      state.second?.free();
      state.second = next;
      $('pane-b').hidden = false;
      if (view && !view2) {
        view2 = makeScene($('pane-b'), view.camera);
        if (state.quality) view2?.renderer.setPixelRatio(state.quality.ratio);
      }
      view?.resize();
      view2?.resize();
      view2?.setMap(next.map_size());
      restart();
      return true;
    } catch (e) {
      showError(`Could not compare with ${name}: ${e.message ?? e}`);
      return false;
    } finally {
      updateLink();
    }
  };
  $('policy2').addEventListener('change', async () => {
    if (!(await setSecond($('policy2').value))) $('policy2').value = '';
  });
  startPolicy().then(async () => {
    const wanted = link.values.policy2;
    if (!wanted) return;
    const second = BUILT_IN[wanted] ? wanted : bundledFile(wanted, state.bundledFiles);
    if (second) {
      $('policy2').value = second;
      if (!(await setSecond(second))) $('policy2').value = '';
    } else {
      const names = ['planner', 'random', ...state.bundledFiles.map((p) => p.file)].join(', ');
      messages.link.push(`policy2 "${wanted}" in the link is none of ${names}; no second pane`);
      showMessages();
    }
  }).finally(() => {
    updateLink();
    document.body.dataset.policyReady = 'true';
  });
  $('bundled').addEventListener('change', async () => {
    const file = $('bundled').value;
    if (file) await loadBundled(file);
  });
  $('sample').addEventListener('change', () => {
    pg.set_sampling($('sample').checked);
    state.second?.set_sampling($('sample').checked);
    updateLink();
  });
  $('pause').addEventListener('click', () => {
    state.paused = !state.paused;
    $('pause').textContent = state.paused ? 'Play' : 'Pause';
  });
  $('step').addEventListener('click', () => { state.stepOnce = true; });
  $('reset').addEventListener('click', restart);
  $('speed').addEventListener('input', () => { $('speed-out').textContent = $('speed').value; updateLink(); });
  $('rays').addEventListener('change', () => { state.showRays = $('rays').checked; updateLink(); });
  // The decision period: 0 plays each policy as it was trained.
  const K = { key: 'k', label: 'Decision period', min: 0, max: 50 };
  const showPeriod = () => {
    const own = Number($('k').value) === 0 ? ' (as trained)' : '';
    $('k-info').textContent = `decides every ${pg.decision_period()} step(s)${own}`;
  };
  $('k').addEventListener('change', () => {
    const r = check(K, $('k').value);
    $('k').classList.toggle('invalid', Boolean(r.error));
    $('k').setAttribute('aria-invalid', r.error ? 'true' : 'false');
    if (r.error) {
      messages.knobs.set('k', r.error);
    } else {
      messages.knobs.delete('k');
      pg.set_decision_period(r.value);
      state.second?.set_decision_period(r.value);
      updateLink();
    }
    showMessages();
    showPeriod();
  });
  // Fast-forward every policy in view: the left pane's, and the right
  // pane's if on.
  const fastForward = () => {
    const panes = [{ label: linkPolicy() ?? 'policy file', policy: pg.policy_name(), bytes: state.policyBytes }];
    if (state.second) {
      panes.push({ label: $('policy2').value, policy: state.second.policy_name(), bytes: state.secondBytes });
    }
    const config = envConfig();
    state.fastForward = startFastForward({ config, seed: applied.seed, sample: $('sample').checked,
      k: Number($('k').value), panes });
  };
  $('ff-run').addEventListener('click', fastForward);
  $('ff-cancel').addEventListener('click', cancelFastForward);
  // The worker compiles its wasm while the page is idle, not when asked.
  (window.requestIdleCallback ?? ((f) => setTimeout(f, 500)))(warmFastForward);

  // Selecting a UAV watches its events; the controls go with the selection.
  const select = (i) => {
    state.selected = i;
    pg.watch(i);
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

  // Fewer pixels when the page cannot draw 50 frames a second (www/quality.js).
  const quality = makeGovernor({
    max: Math.min(window.devicePixelRatio, 2),
    apply: (ratio) => {
      view?.renderer.setPixelRatio(ratio);
      view2?.renderer.setPixelRatio(ratio);
    },
  });
  state.quality = quality;
  const frame = (now) => {
    quality.tick(now);
    const t0 = performance.now();
    const steps = state.paused ? (state.stepOnce ? 1 : 0) : Number($('speed').value);
    state.stepOnce = false;
    if (steps > 0) {
      pg.step(steps);
      state.second?.step(steps);
    }
    if (state.period !== pg.decision_period()) {
      state.period = pg.decision_period();
      showPeriod();
    }
    const policyError = pg.policy_error();
    if (policyError && policyError !== state.policyError) showError(policyError);
    state.policyError = policyError;
    const t1 = performance.now();
    if (view) {
      copyFrame(view, pg, memory, { selected: state.selected, showRays: state.showRays });
      view.renderer.render(view.scene, view.camera);
    }
    if (view2 && state.second) {
      copyFrame(view2, state.second, memory, { showRays: state.showRays });
      view2.renderer.render(view2.scene, view2.camera);
    }
    if (state.second) {
      paneStats('pane-a-stats', linkPolicy() ?? 'policy file', pg);
      paneStats('pane-b-stats', $('policy2').value, state.second);
    } else {
      $('pane-a-stats').textContent = '';
    }
    const t2 = performance.now();
    showStats(pg);
    showProbs(pg, memory, state.selected);
    showSenses(pg, memory, state.selected);
    showEvents(pg, state.selected);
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
    // The second pane's Playground (null when off).
    second: () => state.second,
    // A copy of a playground's building buffer (which: 0 left, 1 right).
    buildings: (which) => {
      const p = which === 1 ? state.second : pg;
      return [...new Float32Array(memory.buffer, p.building_ptr(), p.num_buildings() * Playground.building_stride())];
    },
    // Selects UAV `i` (-1: none) as a click on it would.
    select,
    // Where UAV `i` is drawn in the left pane, in page coordinates.
    screenOf: (i) => {
      const o = i * Playground.uav_stride();
      const u = new Float32Array(memory.buffer, pg.uav_ptr(), pg.num_agents() * Playground.uav_stride());
      const p = new THREE.Vector3(u[o], u[o + 1], u[o + 2]).project(view.camera);
      const r = view.renderer.domElement.getBoundingClientRect();
      return { x: r.left + ((p.x + 1) / 2) * r.width, y: r.top + ((1 - p.y) / 2) * r.height };
    },
    // The last fast-forward's episodes, as they came in.
    fastForward: () => state.fastForward ?? [],
    timing: () => ({ frameMs: state.frameMs, stepMs: state.stepMs, renderMs: state.renderMs, frames: state.frames,
      pixelRatio: state.quality?.ratio }),
    stepsPerSecond: (steps = 500) => {
      const t = performance.now();
      pg.step(steps);
      return (steps * 1000) / (performance.now() - t);
    },
  };
  document.body.dataset.ready = 'true';
}

main().catch((e) => showError(`The playground failed to start: ${e.message ?? e}`));
