// Fast-forward: whole episodes without drawing, off the main thread, on the
// same wasm as the page. Episode e starts from seed + e, as `trainer eval
// --seed` plays them, so the Scores can be checked against it.
//
// In:  { run: { config, seed, episodes, sample, k (0: as trained), panes: [{ policy: 'heuristic' |
//        'random' | 'file', bytes?: Uint8Array }] } } or { cancel: true }.
// Out: { progress: { steps, total } }, { episode: { pane, index, seed, score,
//        small, big, collisions, movement } }, { done: { cancelled } } or
//        { error }. Panes play one after the other, so the worker takes one
//        core and the page keeps the other.

import init, { Playground } from './pkg/fmaac_web.js';

const ready = init();
let cancelled = false;
// Steps between looks at the message queue (a cancel) and progress reports.
const CHUNK = 500;

self.onmessage = async ({ data }) => {
  if (data.cancel) {
    cancelled = true;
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

async function run({ config, seed, episodes, sample, k, panes }) {
  await ready;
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
          done += pg.step(Math.min(CHUNK, len - t));
          self.postMessage({ progress: { steps: done, total } });
          // Let a cancel message in.
          await new Promise((ok) => setTimeout(ok, 0));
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
