// Training in the page: one run of the Rust learners (fmaac-learn, built
// into www/pkg/fmaac_train.js) in this worker, one batch of episodes per
// turn of its loop, so the page keeps drawing and Pause takes effect
// between batches. The module is fetched only when the Train panel starts
// its first run.
//
// In:  { start: { algo, settings, replayEvery, rest } } (settings: KEY=VALUE lines over the
//        default config, as `trainer train --set` takes them), { pause: true }, { resume: true },
//        { rest: r } (pause r times a batch's time after it: see pacer.js),
//        { evaluate: { episodes, seed } }, { save: true }, { defaults: algo, extra }.
// Out: { started: { toml, env, total } }, { records: [...], episodes, seconds } (one object per
//        episode, as a line of a run's metrics.jsonl), { policy: { bytes, episodes } } (every
//        replayEvery batches and at the end), { finished: { seconds } }, { paused }, { evaluation:
//        { trained, random, constants } } (per-episode results of each), { saved: { bytes, toml,
//        episodes } }, { defaults: lines, extra } (the learner's own settings), { error }.

import init, { Trainer, action_names, evaluate, learner_settings } from './pkg/fmaac_train.js';

const ready = init();
let trainer = null;
let paused = false;
let rest = 0;
let replayEvery = 1;
// Which start a loop belongs to: a new start ends the old loop.
let generation = 0;
// Seconds spent in batches, the run's own clock (pauses do not count).
let seconds = 0;

const post = (msg, transfer) => self.postMessage(msg, transfer ?? []);
const fail = (e) => post({ error: String(e?.message ?? e) });

self.onmessage = ({ data }) => {
  if (data.start) start(data.start).catch(fail);
  else if (data.pause) paused = true;
  else if (data.resume && paused) {
    paused = false;
    loop(generation).catch(fail);
  } else if (data.rest !== undefined) rest = data.rest;
  else if (data.evaluate) evaluateNow(data.evaluate);
  else if (data.save) save();
  else if (data.defaults !== undefined) defaults(data);
};

// The learner's own settings with their defaults, for the panel's box.
async function defaults({ defaults: algo, extra }) {
  await ready;
  try {
    post({ defaults: learner_settings(algo), extra });
  } catch (e) {
    fail(e);
  }
}

async function start({ algo, settings, replayEvery: every = 1, rest: first = 0 }) {
  await ready;
  generation += 1;
  trainer?.free();
  trainer = null;
  trainer = new Trainer(algo, settings);
  paused = false;
  rest = first;
  replayEvery = Math.max(1, every);
  seconds = 0;
  post({ started: { toml: trainer.config_toml(), env: trainer.env_json(), total: Number(trainer.total_episodes()) } });
  sendPolicy();
  await loop(generation);
}

function sendPolicy() {
  const bytes = trainer.policy_file();
  post({ policy: { bytes, episodes: Number(trainer.episodes()) } }, [bytes.buffer]);
}

async function loop(gen) {
  let batches = 0;
  while (trainer && gen === generation && !paused && !trainer.is_finished()) {
    const t = performance.now();
    const records = JSON.parse(trainer.play_batch());
    const busy = performance.now() - t;
    seconds += busy / 1000;
    post({ records, episodes: Number(trainer.episodes()), seconds });
    batches += 1;
    if (batches % replayEvery === 0 || trainer.is_finished()) sendPolicy();
    // Let Pause, a new start or the page's pacing in, and the page have the core.
    await new Promise((ok) => setTimeout(ok, busy * rest));
  }
  if (trainer && gen === generation) {
    if (trainer.is_finished()) post({ finished: { seconds } });
    else if (paused) post({ paused: { episodes: Number(trainer.episodes()) } });
  }
}

// The current policy, random play and each constant action on the same
// episodes of the run's scene, as trainer/tests/learning.rs compares them.

function evaluateNow({ episodes, seed }) {
  if (!trainer) return fail('no run to evaluate: start one');
  try {
    const env = trainer.env_json();
    const run = (policy, bytes) => JSON.parse(evaluate(env, policy, bytes, episodes, seed));
    const trained = run('file', trainer.policy_file());
    const random = run('random');
    const constants = Object.fromEntries(action_names().map((a) => [a, run(`constant:${a}`)]));
    post({ evaluation: { episodes, seed, trained, random, constants, atEpisode: Number(trainer.episodes()) } });
  } catch (e) {
    fail(e);
  }
}

function save() {
  if (!trainer) return fail('no run to save: start one');
  try {
    const bytes = trainer.policy_file();
    post({ saved: { bytes, toml: trainer.config_toml(), episodes: Number(trainer.episodes()) } }, [bytes.buffer]);
  } catch (e) {
    fail(e);
  }
}
