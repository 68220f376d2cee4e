// Training in the page end to end: the Train panel loads the learners'
// module only when opened, trains MAPPO on the learning test's scene (2
// UAVs, a 4 x 4 map, no buildings, 200-step episodes, 1 500 episodes) in a
// Web Worker while the page keeps drawing, and the policy it saves beats
// random play and every constant action on the learning test's 40 unseen
// layouts, with the same figures in `trainer eval` as in the page. The
// page is alone in its browser, as in fast-forward.test.mjs. Needs
// `scripts/build-web` and the trainer that `cargo test` built. Writes the
// measured figures to target-e2e/train.json.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { mkdir, readFile, writeFile } from 'node:fs/promises';
import { join } from 'node:path';
import { execFileSync } from 'node:child_process';
import { gzipSync } from 'node:zlib';
import { OUT, TRAINER, WWW, frameRate, framesUntil, launch, openLink, serve } from './harness.mjs';
import * as train from '../../www/pkg/fmaac_train.js';

let server, browser, url;
const figures = {};

before(async () => {
  await train.default({ module_or_path: await readFile(join(WWW, 'pkg/fmaac_train_bg.wasm')) });
  ({ server, url } = await serve());
  browser = await launch();
  await mkdir(OUT, { recursive: true });
});

after(async () => {
  await writeFile(join(OUT, 'train.json'), JSON.stringify(figures, null, 2));
  console.log('measured', JSON.stringify(figures));
  await browser?.close();
  server?.close();
});

// Mean and median of each episode's mean return, as learning.rs takes them.
const returns = (eps) => {
  const r = eps.map((e) => e.mean_return).sort((a, b) => a - b);
  const n = r.length;
  return { mean: r.reduce((a, b) => a + b, 0) / n, median: (r[(n - 1) >> 1] + r[n >> 1]) / 2 };
};

// The same 40 episodes natively: `trainer eval` of `policy` on the scene.
const nativeEval = (policy) => JSON.parse(execFileSync(TRAINER, ['eval', '--policy', policy, '--agents', '2',
  '--map-size', '4', '--buildings', '0', '--steps', '200', '--episodes', '40', '--seed', '10000', '--json'],
{ encoding: 'utf8' })).per_episode;
// A whole run of the Train panel's module outside any page.
const trainInNode = (algo, settings) => {
  const t = new train.Trainer(algo, settings);
  while (!t.is_finished()) t.play_batch();
  const bytes = t.policy_file();
  t.free();
  return bytes;
};
const rows = (eps) => eps.map((e) => [e.seed, e.score, e.small, e.big, e.collisions, e.mean_return]);

test('a run of the module repeats itself from its settings and seed, and not from another seed', () => {
  const small = (seed) => `env.num_agents = 2\nenv.map_size = 4\nenv.num_buildings = 0\nenv.episode_len = 50
episodes = 64\nseed = ${seed}`;
  const a = trainInNode('mappo', small(1));
  assert.ok(Buffer.from(a).equals(Buffer.from(trainInNode('mappo', small(1)))));
  assert.ok(!Buffer.from(a).equals(Buffer.from(trainInNode('mappo', small(2)))));
  assert.throws(() => new train.Trainer('mappo', 'env.num_agents = 0'), /num_agents/);
});

test('the learners\' module is at most 1.5 MB gzipped, apart from the page\'s own', async () => {
  const gz = async (name) => gzipSync(await readFile(join(WWW, 'pkg', name)), { level: 9 }).length;
  figures.train_wasm_gzip_bytes = await gz('fmaac_train_bg.wasm');
  figures.page_wasm_gzip_bytes = await gz('fmaac_web_bg.wasm');
  assert.ok(figures.train_wasm_gzip_bytes <= 1_500_000, `${figures.train_wasm_gzip_bytes} bytes gzipped`);
  // The page's module holds no learner: a fifth of the size or less.
  assert.ok(figures.page_wasm_gzip_bytes * 5 < figures.train_wasm_gzip_bytes);
});

test('the page loads the learners only when the Train panel opens', async () => {
  const { page, errors } = await openLink(browser, url, '#speed=1');
  const fetched = [];
  page.on('request', (r) => fetched.push(r.url()));
  try {
    await page.waitForTimeout(1000);
    assert.ok(!fetched.some((u) => u.includes('fmaac_train')), `fetched before opening: ${fetched.join(', ')}`);
    await page.click('#train summary');
    await page.waitForFunction(() => document.querySelector('#train-more').value.includes('mappo.lr_actor'));
    assert.ok(fetched.some((u) => u.endsWith('fmaac_train_bg.wasm')), 'the panel fetched the learners');
    // The panel's settings travel in the link.
    await page.fill('#train-form [name=tseed]', '7');
    await page.dispatchEvent('#train-form [name=tseed]', 'change');
    assert.match(page.url(), /&train=mappo&tseed=7$/);
    assert.deepEqual(errors, []);
  } finally {
    await page.close();
  }
});

test('MAPPO trained in the page beats random and constant play, and trainer eval agrees', async () => {
  // The learning test's scene is the panel's default; the link opens it.
  const { page, errors } = await openLink(browser, url, '#speed=1&train=mappo&tseed=1');
  try {
    await page.waitForFunction(() => document.querySelector('#train-more').value.includes('mappo.lr_actor'));
    await page.waitForFunction(() => window.fmaac.timing().frames > 30);
    await page.waitForTimeout(2000);
    figures.page_fps_before_training = await frameRate(page, 2000);
    const probe = framesUntil(page, 'training', 'finished');
    await page.click('#train-start');
    // Pause holds the run between batches; Resume goes on from there.
    await page.waitForFunction(() => window.fmaac.training().episodes >= 64);
    await page.click('#train-pause');
    await page.waitForFunction(() => document.body.dataset.training === 'paused');
    const held = await page.evaluate(() => window.fmaac.training().episodes);
    await page.waitForTimeout(1000);
    assert.equal(await page.evaluate(() => window.fmaac.training().episodes), held, 'nothing trains while paused');
    // The view flies the policy as it stands.
    assert.match(await page.textContent('#policy-info'), /^training run, episode \d+: mappo/);
    assert.equal(await page.textContent('#stat-uavs'), '2');
    await page.click('#train-pause');
    const { seconds, fps } = await probe;
    const training = await page.evaluate(() => window.fmaac.training());
    figures.training_wall_seconds = seconds;
    figures.training_seconds = training.seconds;
    figures.page_fps_during_training = fps;
    assert.equal(training.episodes, 1500);
    assert.ok(seconds <= 180, `training took ${seconds.toFixed(1)} s of wall time, over 3 minutes`);
    const floor = Math.min(30, 0.7 * figures.page_fps_before_training);
    assert.ok(fps >= floor, `the page drew ${fps.toFixed(1)} frames a second while training, under ${floor.toFixed(1)} `
      + `(${figures.page_fps_before_training.toFixed(1)} before)`);

    // The evaluation that follows the run.
    await page.waitForFunction(() => document.body.dataset.trainEval === '1500', null, { timeout: 60_000 });
    const ev = (await page.evaluate(() => window.fmaac.training())).evaluation;
    const trained = returns(ev.trained);
    const random = returns(ev.random);
    const constants = Object.entries(ev.constants).map(([a, eps]) => [a, returns(eps)]);
    const bestMean = constants.reduce((b, c) => (c[1].mean > b[1].mean ? c : b));
    const bestMedian = constants.reduce((b, c) => (c[1].median > b[1].median ? c : b));
    Object.assign(figures, { trained, random, best_constant_mean: bestMean, best_constant_median: bestMedian });
    assert.ok(trained.mean > random.mean + 2, `trained ${trained.mean} vs random ${random.mean}`);
    assert.ok(trained.median > random.median, `median ${trained.median} vs random ${random.median}`);
    assert.ok(trained.mean > bestMean[1].mean + 2, `trained ${trained.mean} vs ${bestMean[0]} ${bestMean[1].mean}`);
    assert.ok(trained.median > bestMedian[1].median, `median ${trained.median} vs ${bestMedian[0]}`);
    assert.match(await page.textContent('#train-eval-out'), /^After 1500 episodes, greedy, on 40 layouts/);

    // The saved file plays natively to the page's figures, episode by episode.
    const [download] = await Promise.all([page.waitForEvent('download'), page.click('#train-save')]);
    assert.equal(download.suggestedFilename(), 'fmaac-page-mappo-s1-e1500.safetensors');
    const file = join(OUT, download.suggestedFilename());
    await download.saveAs(file);
    // The same settings and seed train the same policy outside the page:
    // the module in node, with no worker, pacing or pause.
    const settings = await page.evaluate(() => window.fmaac.training().settings);
    const t0 = performance.now();
    const again = trainInNode('mappo', settings);
    figures.node_training_seconds = (performance.now() - t0) / 1000;
    assert.ok(Buffer.from(again).equals(await readFile(file)), 'node trained another policy from the same settings');
    assert.deepEqual(rows(nativeEval(file)), rows(ev.trained));
    assert.deepEqual(rows(nativeEval('random')), rows(ev.random));
    assert.deepEqual(rows(nativeEval('constant:down')), rows(ev.constants.down));
    // The saved config is one `trainer train --config` takes.
    const [conf] = await Promise.all([page.waitForEvent('download'), page.click('#train-save-config')]);
    const toml = join(OUT, conf.suggestedFilename());
    await conf.saveAs(toml);
    const printed = execFileSync(TRAINER, ['train', '--config', toml, '--print-config'], { encoding: 'utf8' });
    assert.match(printed, /^algo = "mappo"$/m);
    assert.match(printed, /^episodes = 1500$/m);
    assert.match(printed, /^seed = 1$/m);
    assert.match(await readFile(toml, 'utf8'), /^num_agents = 2$/m);
    assert.deepEqual(errors, []);
  } finally {
    await page.close();
  }
});
