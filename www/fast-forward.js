// Fast-forward: whole episodes in a Web Worker (worker.js) running the same
// wasm, so the page keeps its frame rate (one worker, warmed at start-up,
// paced by the page's own frame rate: pacer.js); a progress bar, a cancel
// button, and per-episode bars of Score, big cargo and collisions for each
// pane.

import { check } from './knobs.js';
import { makePacer } from './pacer.js';

const $ = (id) => document.getElementById(id);
// One worker, started ahead of the first run (warmFastForward) and kept,
// so a run does not wait for a new thread to fetch and compile the wasm.
let worker = null;
let running = false;
// Counts runs, so a finished run's pacing loop stops even when the next run
// starts on the same worker before its next frame.
let runs = 0;

function ensureWorker() {
  worker ??= new Worker(new URL('./worker.js', import.meta.url), { type: 'module' });
  return worker;
}

// Starts the worker (and its wasm) while the page is idle.
export function warmFastForward() {
  ensureWorker();
}

// Per-episode results of a fast-forward: three rows of bars (Score, big
// cargo, collisions), each scaled to its own largest value, one bar per
// pane and episode (left pane blue, right pane orange).
const PANE_COLOURS = ['#4da3ff', '#ffa94d'];

function drawEpisodes(series, episodes) {
  const c = $('ff-chart');
  const ctx = c.getContext('2d');
  ctx.clearRect(0, 0, c.width, c.height);
  const rows = [['Score', 'score'], ['big', 'big'], ['collisions', 'collisions']];
  const h = c.height / rows.length;
  const all = series.flatMap((s) => s.episodes);
  const slot = (c.width - 70) / Math.max(episodes, 1);
  const w = slot / Math.max(series.length, 1);
  ctx.font = '10px system-ui';
  rows.forEach(([name, key], r) => {
    const top = r * h;
    const max = Math.max(1, ...all.map((e) => e[key]));
    series.forEach((s, p) => {
      ctx.fillStyle = PANE_COLOURS[p];
      s.episodes.forEach((e) => {
        const bar = (e[key] / max) * (h - 14);
        ctx.fillRect(66 + e.index * slot + p * w, top + h - 4 - bar, Math.max(w - 1, 1), bar);
      });
    });
    ctx.fillStyle = '#9aa4b2';
    ctx.fillText(`${name} (max ${Number.isInteger(max) ? max : max.toFixed(1)})`, 2, top + h / 2 + 3);
  });
}

// Plays `episodes` (the page's knob) of `config` from `seed` for each of
// `panes` ({ label, policy: 'planner' | 'random' | 'file', bytes }).
// Returns the results, filled in as episodes finish: [{ label, episodes }].
export function startFastForward({ config, seed, sample, k, panes }) {
  const episodes = check({ label: 'Episodes', min: 1, max: 1000 }, $('ff-episodes').value);
  if (episodes.error) {
    $('ff-summary').textContent = episodes.error;
    return [];
  }
  // A run still going is dropped with its worker; otherwise the warm one serves.
  if (running) {
    worker?.terminate();
    worker = null;
  }
  const w = ensureWorker();
  running = true;
  const run = ++runs;
  const results = panes.map((p) => ({ label: p.label, episodes: [] }));
  $('ff-run').disabled = true;
  $('ff-cancel').disabled = false;
  $('ff-progress').value = 0;
  $('ff-summary').textContent = `running ${episodes.value} episodes of ${config.episode_len} steps...`;
  drawEpisodes(results, episodes.value);
  const finish = (text, broken = false) => {
    $('ff-run').disabled = false;
    $('ff-cancel').disabled = true;
    $('ff-summary').textContent = text;
    running = false;
    if (broken) {
      w.terminate();
      if (worker === w) worker = null;
    }
    document.body.dataset.fastForward = 'done';
  };
  w.onmessage = ({ data }) => {
    if (data.progress) $('ff-progress').value = data.progress.steps / data.progress.total;
    if (data.episode) {
      results[data.episode.pane].episodes.push(data.episode);
      drawEpisodes(results, episodes.value);
    }
    if (data.error) finish(`fast-forward failed: ${data.error}`, true);
    if (data.done) {
      const line = ({ label, episodes: eps }) => {
        const n = eps.length;
        const mean = (key) => (n ? eps.reduce((a, e) => a + e[key], 0) / n : 0);
        return `${label}: ${n} episodes, mean Score ${mean('score').toFixed(2)}, big ${mean('big').toFixed(2)}, `
          + `collisions ${mean('collisions').toFixed(1)}`;
      };
      finish(`${data.done.cancelled ? 'cancelled' : 'done'}. ${results.map(line).join('; ')}`);
    }
  };
  w.onerror = (e) => finish(`fast-forward failed: ${e.message}`, true);
  document.body.dataset.fastForward = 'running';
  // The page's frames set how long the worker rests between chunks; a
  // hidden page draws nothing, so the worker runs at full speed meanwhile.
  const pacer = makePacer({ apply: (rest) => document.hidden || w.postMessage({ rest }) });
  const pace = (now) => {
    if (!running || run !== runs) {
      document.removeEventListener('visibilitychange', onVisibility);
      return;
    }
    pacer.tick(now);
    requestAnimationFrame(pace);
  };
  const onVisibility = () => w.postMessage({ rest: document.hidden ? 0 : pacer.rest });
  document.addEventListener('visibilitychange', onVisibility);
  requestAnimationFrame(pace);
  w.postMessage({ run: { config, seed, episodes: episodes.value, sample, k, rest: pacer.rest,
    panes: panes.map((p) => ({ policy: p.policy, bytes: p.policy === 'file' ? p.bytes : undefined })) } });
  return results;
}

// Asks the running fast-forward to stop after its current chunk of steps.
export function cancelFastForward() {
  if (running) worker?.postMessage({ cancel: true });
}
