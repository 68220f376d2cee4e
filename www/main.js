// The playground page: Rust (wasm) owns the simulation, the page owns the
// frame. This file wires the page together; each concern has its module:
// messages.js (errors and the knobs' world), link.js (the URL hash),
// policies.js (who flies each pane), pilot.js (selecting and flying a UAV),
// panel.js (the side panel), frames.js (the frame loop), scene.js (three.js),
// fast-forward.js (whole episodes in a worker) and train.js (the Train
// panel: learning in a worker).

import init, { Playground } from './pkg/fmaac_web.js';
import * as THREE from 'three';
import { WORLD, check, knobOfConfigError, parseHash } from './knobs.js';
import { cancelFastForward, startFastForward, warmFastForward } from './fast-forward.js';
import { makeScene } from './scene.js';
import { makeGovernor } from './quality.js';
import { $, knobInput, markKnob, messages, showError, showMessages, worldConfig } from './messages.js';
import { makeLink } from './link.js';
import { makePolicies } from './policies.js';
import { installPilot } from './pilot.js';
import { startFrames } from './frames.js';
import { makeTrainPanel } from './train.js';

const state = { paused: false, stepOnce: false, showRays: false, selected: -1, history: [], frameMs: 0, stepMs: 0,
  renderMs: 0, frames: 0, second: null, view: null, view2: null };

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
  state.view = makeScene($('pane-a'));
  const { view } = state;
  if (view) view.setMap(pg.map_size());

  const page = {
    pg,
    state,
    applied,
    link,
    // The applied world as an EnvConfig (the knobs without the seed).
    envConfig: () => Object.fromEntries(WORLD.filter((k) => k.field !== 'seed').map((k) => [k.field, applied[k.field]])),
    // Both panes start the episode of `applied.seed` again.
    restart: () => {
      pg.reset(applied.seed);
      state.second?.reset(applied.seed);
      state.history = [];
    },
    updateLink: () => {},
  };
  const policies = makePolicies(page);
  const train = makeTrainPanel(page);
  page.updateLink = makeLink(page, policies.linkPolicy, train.linkValues);
  const { updateLink, restart } = page;
  // The Train panel shows its run in the left pane: its scene, then each
  // policy it sends, from the start of an episode.
  page.loadPolicy = (bytes, label) => policies.loadBytes(bytes, label);
  page.showWorld = (env) => {
    for (const knob of WORLD) {
      if (knob.field !== 'seed' && env[knob.field] !== undefined) knobInput(knob).value = String(env[knob.field]);
    }
    applyWorld();
  };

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
      if (state.view2) state.view2.setMap(pg.map_size());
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
  policies.install();
  train.install(link);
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
    const panes = [{ label: policies.linkPolicy() ?? 'policy file', policy: pg.policy_name(), bytes: state.policyBytes }];
    if (state.second) {
      panes.push({ label: $('policy2').value, policy: state.second.policy_name(), bytes: state.secondBytes });
    }
    state.fastForward = startFastForward({ config: page.envConfig(), seed: applied.seed, sample: $('sample').checked,
      k: Number($('k').value), panes });
  };
  $('ff-run').addEventListener('click', fastForward);
  $('ff-cancel').addEventListener('click', cancelFastForward);
  // The worker compiles its wasm while the page is idle, not when asked.
  (window.requestIdleCallback ?? ((f) => setTimeout(f, 500)))(warmFastForward);

  const select = installPilot(pg, state, view);
  updateLink();
  showMessages();

  // Fewer pixels when the page cannot draw 50 frames a second (www/quality.js).
  state.quality = makeGovernor({
    max: Math.min(window.devicePixelRatio, 2),
    apply: (ratio) => {
      state.view?.renderer.setPixelRatio(ratio);
      state.view2?.renderer.setPixelRatio(ratio);
    },
  });
  startFrames({ pg, memory, state, showPeriod, paneLabel: () => policies.linkPolicy() ?? 'policy file' });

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
    // How far the map's corners reach across the left pane (under 1: all
    // in view); the right pane shares its camera.
    mapExtent: () => state.view?.mapExtent(),
    // The last fast-forward's episodes, as they came in.
    fastForward: () => state.fastForward ?? [],
    // The Train panel's run: its state, episodes, training seconds, its
    // settings (`trainer train --set` lines) and config, and its last
    // evaluation.
    training: () => ({ state: train.run.state, episodes: train.run.records.length, records: train.run.records,
      seconds: train.run.seconds, settings: train.run.settings, toml: train.run.toml,
      evaluation: train.run.evaluation }),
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
