// Fast-forward: whole episodes without drawing, off the main thread, on the
// same wasm as the page. Episode e starts from seed + e, as `trainer eval
// --seed` plays them, so the Scores can be checked against it.
//
// In:  { run: { config, seed, episodes, sample, k (0: as trained), rest (as below), panes: [{
//        policy: 'planner' | 'random' | 'file', bytes?: Uint8Array }] } }, { cancel: true } or
//        { rest: r } (after each chunk, pause r times the time it took: the
//        page raises r while its own frames are slow, see fast-forward.js).
// Out: { progress: { steps, total } }, { episode: { pane, index, seed, score,
//        small, big, collisions, movement } }, { done: { cancelled } } or
//        { error }. Panes play one after the other, so the worker takes at
//        most one core.

import init, { Playground } from './pkg/fmaac_web.js';

const ready = init();
let cancelled = false;
// How long to pause after each chunk, as a multiple of the chunk's own
// time: 0 on a machine with a core to spare, more where the worker and the
// page share too few cores (set by the page, one run at a time).
let rest = 0;
// Steps between looks at the message queue (a cancel) and progress reports.
const CHUNK = 500;

self.onmessage = async ({ data }) => {
  if (data.cancel) {
    cancelled = true;
    return;
  }
  if (data.rest !== undefined) {
    rest = data.rest;
    return;
  }
  if (data.run) {
    cancelled = false;
    try {
      await run(data.run);
    } catch (e) {
      self.postMessage({ error: String(e.message ?? e) });
    }
  }
};

async function run({ config, seed, episodes, sample, k, panes, rest: first = 0 }) {
  await ready;
  rest = first;
  const len = config.episode_len;
  const total = panes.length * episodes * len;
  let done = 0;
  for (const [pane, { policy, bytes }] of panes.entries()) {
    const pg = new Playground(JSON.stringify(config), seed);
    try {
      if (policy === 'file') pg.load_policy(bytes);
      else pg.set_policy(policy);
      pg.set_sampling(Boolean(sample));
      pg.set_decision_period(k ?? 0);
      for (let e = 0; e < episodes; e++) {
        pg.reset((seed + e) >>> 0);
        for (let t = 0; t < len; t += CHUNK) {
          const start = performance.now();
          done += pg.step(Math.min(CHUNK, len - t));
          const busy = performance.now() - start;
          self.postMessage({ progress: { steps: done, total } });
          // Let a cancel or a rest message in, and the page have the core.
          await new Promise((ok) => setTimeout(ok, busy * rest));
          if (cancelled) {
            self.postMessage({ done: { cancelled: true } });
            return;
          }
        }
        const s = pg.stats();
        self.postMessage({ episode: { pane, index: e, seed: seed + e, score: s.score, small: s.small, big: s.big,
          collisions: s.collisions, movement: s.movement } });
        s.free();
      }
    } finally {
      pg.free();
    }
  }
  self.postMessage({ done: { cancelled: false } });
}
