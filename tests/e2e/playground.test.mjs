// End-to-end test of the playground page in Debian's Chromium, driven by
// playwright-core: it loads without console errors, draws a non-blank
// canvas, starts on the policy its index marks as default (the bundled
// F-MAAC policy, which delivers cargo there), reacts to the
// UAV knob, says what is wrong with a knob in its own words, restores a
// scene from its link, shows what a selected UAV senses as the native env
// computes it, lets a UAV be flown by keyboard, runs a second policy side
// by side, survives a corrupt policy file and meets its frame budget
// (fast-forward has its own file: it measures the frame rate of a page
// alone in its browser).
// Needs `scripts/build-web` first. Writes a screenshot and the measured figures
// to target-e2e/.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { mkdir, writeFile, copyFile, readFile } from 'node:fs/promises';
import { join } from 'node:path';
import { gzipSync } from 'node:zlib';
import { OUT, ROOT, WWW, launch, openLink as harnessOpenLink, serve } from './harness.mjs';

let server, browser, page, url;
const consoleErrors = [];
const figures = {};

before(async () => {
  ({ server, url } = await serve());
  browser = await launch();
  page = await browser.newPage({ viewport: { width: 1280, height: 720 } });
  page.on('console', (m) => { if (m.type() === 'error') consoleErrors.push(m.text()); });
  page.on('pageerror', (e) => consoleErrors.push(String(e)));
  await page.goto(url);
  await page.waitForSelector('body[data-ready=true]', { state: 'attached', timeout: 30_000 }).catch((e) => {
    throw new Error(`the page did not start: ${consoleErrors.join(' | ')} ${e.message}`);
  });
  await mkdir(OUT, { recursive: true });
});

after(async () => {
  await writeFile(join(OUT, 'figures.json'), JSON.stringify(figures, null, 2));
  console.log('measured', JSON.stringify(figures));
  await browser?.close();
  server?.close();
});

const stepCount = async () => Number((await page.textContent('#stat-steps')).split(' ')[0]);

test('the page loads without console errors and the simulation runs', async () => {
  const first = await stepCount();
  await page.waitForTimeout(1000);
  assert.ok((await stepCount()) > first, 'steps advance');
  assert.deepEqual(consoleErrors, []);
});

test('the bundled F-MAAC policy drives the UAVs from the start and delivers cargo', async () => {
  assert.equal(await page.inputValue('#bundled'), 'fmaac.safetensors');
  assert.match(await page.textContent('#policy-info'), /fmaac/);
  await page.fill('#speed', '20');
  await page.dispatchEvent('#speed', 'input');
  await page.waitForFunction(() => Number(document.querySelector('#stat-score').textContent) > 0, null,
    { timeout: 60_000 });
  figures.steps_to_first_delivery = await stepCount();
});

test('the canvas is not blank', async () => {
  // A busy moment for the picture: fast-forward with the rays drawn.
  await page.fill('#speed', '20');
  await page.dispatchEvent('#speed', 'input');
  await page.check('#rays');
  await page.waitForTimeout(2500);
  await page.fill('#speed', '1');
  await page.dispatchEvent('#speed', 'input');
  const shot = join(OUT, 'playground.png');
  await page.screenshot({ path: shot });
  if (process.env.UPDATE_SCREENSHOT) await copyFile(shot, join(ROOT, 'docs/images/playground.png'));
  const distinct = await page.evaluate(() => {
    const c = document.querySelector('#view canvas');
    const probe = document.createElement('canvas');
    probe.width = 160;
    probe.height = 90;
    const ctx = probe.getContext('2d');
    ctx.drawImage(c, 0, 0, probe.width, probe.height);
    const px = ctx.getImageData(0, 0, probe.width, probe.height).data;
    const colours = new Set();
    for (let i = 0; i < px.length; i += 4) colours.add((px[i] >> 4) << 8 | (px[i + 1] >> 4) << 4 | (px[i + 2] >> 4));
    return colours.size;
  });
  figures.distinct_canvas_colours = distinct;
  assert.ok(distinct >= 8, `only ${distinct} distinct colours on the canvas`);
});

test('the UAV knob changes the UAV count', async () => {
  await page.fill('input[name=num_agents]', '12');
  await page.dispatchEvent('input[name=num_agents]', 'change');
  await page.waitForFunction(() => document.querySelector('#stat-uavs').textContent === '12');
  await page.fill('input[name=num_agents]', '0');
  await page.dispatchEvent('input[name=num_agents]', 'change');
  await page.waitForFunction(() => document.querySelector('#error').textContent
    .includes('UAVs must be a whole number from 1 to 64, not 0'));
  assert.equal(await page.textContent('#stat-uavs'), '12', 'an invalid knob keeps the running world');
  await page.fill('input[name=num_agents]', '12');
  await page.dispatchEvent('input[name=num_agents]', 'change');
  await page.waitForFunction(() => document.querySelector('#error').textContent === '');
});

test("a knob's error names the knob and its range, marks it, and leaves the other knobs working", async () => {
  const error = () => page.textContent('#error');
  const before = await stepCount();
  await page.fill('input[name=num_buildings]', '-1');
  await page.dispatchEvent('input[name=num_buildings]', 'change');
  await page.waitForFunction(() => document.querySelector('#error').textContent.includes('Buildings'));
  assert.equal(await error(), 'Buildings must be a whole number from 0 to 100, not -1');
  assert.equal(await page.getAttribute('input[name=num_buildings]', 'aria-invalid'), 'true');
  // The scene keeps running: no new episode.
  await page.waitForFunction((b) => Number(document.querySelector('#stat-steps').textContent.split(' ')[0]) > b + 5,
    before);
  // Another knob still applies, and the marked one keeps saying what is wrong.
  await page.fill('input[name=num_agents]', '7');
  await page.dispatchEvent('input[name=num_agents]', 'change');
  await page.waitForFunction(() => document.querySelector('#stat-uavs').textContent === '7');
  assert.equal(await error(), 'Buildings must be a whole number from 0 to 100, not -1');
  assert.equal(await page.evaluate(() => window.fmaac.playground.num_buildings()), 3, 'the last valid Buildings');
  // A value in range that the map cannot hold: the environment's own
  // check, told with the knob's label. (Map 9: 81 cells.)
  await page.fill('input[name=num_buildings]', '3');
  await page.fill('input[name=map_size]', '9');
  await page.dispatchEvent('input[name=map_size]', 'change');
  await page.waitForFunction(() => document.querySelector('#error').textContent === '');
  await page.fill('input[name=num_buildings]', '100');
  await page.dispatchEvent('input[name=num_buildings]', 'change');
  await page.waitForFunction(() => document.querySelector('#error').textContent.startsWith('Buildings does not fit'));
  assert.equal(await page.getAttribute('input[name=num_buildings]', 'aria-invalid'), 'true');
  assert.equal(await page.evaluate(() => window.fmaac.playground.num_buildings()), 3);
  await page.fill('input[name=num_buildings]', '3');
  await page.fill('input[name=map_size]', '13');
  await page.fill('input[name=num_agents]', '5');
  await page.dispatchEvent('input[name=num_agents]', 'change');
  await page.waitForFunction(() => document.querySelector('#error').textContent === '');
  assert.equal(await page.getAttribute('input[name=num_buildings]', 'aria-invalid'), 'false');
});

/// Runs `body` on a fresh page opened at `hash` (once its policy is
/// chosen), then checks that the page threw nothing and closes it.
async function withLink(hash, body) {
  const { other, errors } = await openLink(hash);
  try {
    await body(other);
    assert.deepEqual(errors, []);
  } finally {
    await other.close();
  }
}

/// A fresh page opened at `hash`, once its policy is chosen.
async function openLink(hash) {
  const { page: other, errors } = await harnessOpenLink(browser, url, hash);
  return { other, errors };
}

test('a link restores the scene it names', async () => {
  await withLink('#uavs=8&seed=3&policy=planner&speed=4', async (other) => {
    await other.waitForFunction(() => document.querySelector('#stat-uavs').textContent === '8');
    assert.equal(await other.inputValue('#policy'), 'planner');
    assert.equal(await other.inputValue('#speed'), '4');
    assert.equal(await other.inputValue('input[name=seed]'), '3');
    assert.equal(await other.textContent('#error'), '');
    assert.match(other.url(), /#uavs=8&buildings=3&map=13&small=100&big=100&steps=3000&seed=3&speed=4&sample=0&rays=0&k=0&policy=planner$/);
  });
});

test('the decision period knob overrides the trained one and travels in the link', async () => {
  await withLink('#policy=maac.safetensors&k=1&speed=0', async (other) => {
    assert.equal(await other.evaluate(() => window.fmaac.playground.decision_period()), 1);
    await other.waitForFunction(() => document.querySelector('#k-info').textContent === 'decides every 1 step(s)');
    await other.fill('#k', '0');
    await other.dispatchEvent('#k', 'change');
    await other.waitForFunction(() => document.querySelector('#k-info').textContent.endsWith('(as trained)'));
    const trained = await other.evaluate(() => window.fmaac.playground.decision_period());
    assert.ok(trained > 1, `the bundled MAAC file decides every ${trained} steps`);
    assert.match(other.url(), /&k=0&/);
    await other.fill('#k', '51');
    await other.dispatchEvent('#k', 'change');
    await other.waitForFunction(() => document.querySelector('#error').textContent
      === 'Decision period must be a whole number from 0 to 50, not 51');
    assert.equal(await other.evaluate(() => window.fmaac.playground.decision_period()), trained);
  });
});

test('a link may name a bundled policy by its stem or its label', async () => {
  await withLink('#policy=maac&policy2=F-MAAC%20(trained)&speed=0', async (other) => {
    await other.waitForFunction(() => document.body.dataset.policyReady === 'true');
    assert.equal(await other.inputValue('#bundled'), 'maac.safetensors');
    assert.equal(await other.inputValue('#policy2'), 'fmaac.safetensors');
    assert.doesNotMatch(await other.textContent('#error'), /in the link/);
    assert.match(other.url(), /&policy=maac.safetensors&policy2=fmaac.safetensors$/);
  });
});

test('a link with an invalid value says so and runs on the default', async () => {
  await withLink('#uavs=banana&policy=nobody.safetensors', async (other) => {
    await other.waitForFunction(() => document.querySelector('#stat-uavs').textContent === '5');
    const message = await other.textContent('#error');
    assert.match(message, /UAVs must be a whole number from 1 to 64, not "banana" \(from the link\); using 5/);
    assert.match(message, /policy "nobody.safetensors" in the link is none of planner, random, fmaac.safetensors/);
    assert.equal(await other.inputValue('#bundled'), 'fmaac.safetensors', 'the default policy flies');
    const before = Number((await other.textContent('#stat-steps')).split(' ')[0]);
    await other.waitForTimeout(500);
    assert.ok(Number((await other.textContent('#stat-steps')).split(' ')[0]) > before, 'it runs');
  });
});

test('a copied link reproduces the same Score after the same number of steps', async () => {
  // Paused (speed 0), so both pages take exactly the steps asked for.
  const first = await openLink('#uavs=6&buildings=4&seed=11&speed=0&sample=1&policy=maac.safetensors');
  const run = (p) => p.evaluate(() => {
    window.fmaac.playground.step(1500);
    const s = window.fmaac.playground.stats();
    const r = { steps: s.steps, score: s.score, collisions: s.collisions, big: s.big };
    s.free();
    return r;
  });
  try {
    await first.other.click('#copy-link');
    const copied = await first.other.inputValue('#link');
    assert.match(copied, /sample=1&rays=0&k=0&policy=maac.safetensors$/);
    const a = await run(first.other);
    const second = await openLink(new URL(copied).hash);
    try {
      const b = await run(second.other);
      figures.link_replay = a;
      assert.equal(a.steps, 1500);
      assert.deepEqual(b, a);
      assert.deepEqual([...first.errors, ...second.errors], []);
    } finally {
      await second.other.close();
    }
  } finally {
    await first.other.close();
  }
});

test("the sensor view shows the selected UAV's observation as the native env computes it", async () => {
  // web/tests/fingerprints.json pins UAV 1's observation after 200 planner
  // steps on the page's default world, seed 3, from the native build.
  const pinned = JSON.parse(await readFile(join(ROOT, 'web/tests/fingerprints.json'), 'utf8')).planner_observation_200;
  const expected = [...new Float32Array(new Uint32Array(pinned).buffer)];
  await withLink('#seed=3&policy=planner&speed=0', async (other) => {
    await other.evaluate(() => { window.fmaac.playground.step(200); window.fmaac.select(1); });
    await other.waitForFunction((n) => document.querySelectorAll('#senses .sense[data-value]').length === n,
      expected.length);
    const shown = await other.$$eval('#senses .sense', (rows) => rows.map((r) => ({
      index: Number(r.dataset.index), value: Number(r.dataset.value), label: r.children[0].textContent })));
    assert.deepEqual(shown.map((r) => r.value), expected);
    assert.deepEqual(shown.map((r) => r.index), expected.map((_, i) => i), 'in vector order');
    assert.equal(shown[27].label, 'x');
    assert.equal(shown[shown.length - 1].label, 'destination distance');
    assert.ok(expected.some((v) => v !== 0) && expected.some((v) => v !== 1), 'a real observation');
    const shot = join(OUT, 'sensors.png');
    await other.evaluate(() => document.querySelector('#selected').scrollIntoView());
    await other.screenshot({ path: shot });
    if (process.env.UPDATE_SCREENSHOT) await copyFile(shot, join(ROOT, 'docs/images/sensors.png'));
  });
});

test('a keyboard-flown UAV moves as the keys say, and its events are logged', async () => {
  const { other, errors } = await openLink('#seed=3&policy=planner&speed=0');
  // INS position (the planner reads world units).
  const where = () => other.evaluate(() => [...window.fmaac.playground.observation(2)].slice(27, 30));
  const step = (n) => other.evaluate((k) => window.fmaac.playground.step(k), n);
  try {
    await other.evaluate(() => window.fmaac.select(2));
    await other.check('#pilot');
    assert.equal(await other.evaluate(() => window.fmaac.playground.pilot()), 2);
    await other.keyboard.down('e');
    await step(40);
    await other.keyboard.up('e');
    const [x0, y0, z0] = await where();
    assert.ok(y0 > 3, `E flies up: y ${y0}`);
    await other.keyboard.down('d');
    await step(50);
    const [x1, , z1] = await where();
    assert.ok(x1 - x0 > 3 && Math.abs(z1 - z0) < 0.05, `D flies +x: ${x0},${z0} -> ${x1},${z1}`);
    await other.keyboard.up('d');
    await other.keyboard.down('ArrowUp');
    await step(50);
    const [x2, , z2] = await where();
    assert.ok(z2 - z1 > 3 && Math.abs(x2 - x1) < z2 - z1, `ArrowUp flies +z (x drifts on): ${x1},${z1} -> ${x2},${z2}`);
    await other.keyboard.up('ArrowUp');
    assert.equal(await other.evaluate(() => window.fmaac.playground.actions()[2]), 0, 'no key: hover');
    // Given back: the planner flies it, and the log fills with its events.
    await other.uncheck('#pilot');
    assert.equal(await other.evaluate(() => window.fmaac.playground.pilot()), -1);
    await step(1500);
    await other.waitForFunction(() => document.querySelector('#events').children.length > 0);
    assert.match(await other.textContent('#events'), /step \d+: picked up small cargo \(\+\d/);
    assert.match(await other.textContent('#uav-return'), /^UAV 2's return this episode: -?\d/);
    assert.deepEqual(errors, []);
  } finally {
    await other.close();
  }
});

test('side by side: a second policy in lockstep on the same layout, within the frame budget', async () => {
  await withLink('#seed=5&policy=planner&policy2=maac.safetensors&speed=4', async (other) => {
    await other.waitForFunction(() => !document.querySelector('#pane-b').hidden);
    assert.equal(await other.locator('#view canvas').count(), 2);
    const [a, b] = await other.evaluate(() => [window.fmaac.buildings(0), window.fmaac.buildings(1)]);
    assert.ok(a.length > 0);
    assert.deepEqual(b, a, 'identical building buffers');
    assert.deepEqual(await other.evaluate(() => [window.fmaac.playground.policy_name(), window.fmaac.second().policy_name()]),
      ['planner', 'file']);
    assert.match(other.url(), /policy=planner&policy2=maac.safetensors$/);
    // Lockstep: both panes at the same step, each with its own figures.
    await other.waitForFunction(() => window.fmaac.playground.stats().steps > 200);
    const steps = await other.evaluate(() => [window.fmaac.playground.stats().steps, window.fmaac.second().stats().steps]);
    assert.equal(steps[0], steps[1]);
    assert.match(await other.textContent('#pane-a-stats'), /^planner: Score [\d.]+ · big \d+ · collisions \d+$/);
    assert.match(await other.textContent('#pane-b-stats'), /^maac.safetensors: Score [\d.]+ · big \d+ · collisions \d+$/);
    const settle = async () => {
      const f0 = (await other.evaluate(() => window.fmaac.timing())).frames;
      await other.waitForFunction((f) => window.fmaac.timing().frames > f + 60, f0, { timeout: 60_000 });
      return other.evaluate(() => window.fmaac.timing());
    };
    await other.fill('#speed', '1');
    await other.dispatchEvent('#speed', 'input');
    const two = await settle();
    figures.two_panes_frame_ms = two.frameMs;
    assert.ok(two.frameMs < 16, `two panes of 5 UAVs: ${two.frameMs.toFixed(2)} ms of script per frame`);
    // Fast-forward plays every policy in view, on the same seeds.
    await other.fill('#ff-episodes', '2');
    await other.fill('input[name=episode_len]', '300');
    await other.dispatchEvent('input[name=episode_len]', 'change');
    await other.click('#ff-run');
    await other.waitForFunction(() => document.body.dataset.fastForward === 'done', null, { timeout: 60_000 });
    const series = await other.evaluate(() => window.fmaac.fastForward());
    assert.deepEqual(series.map((s) => [s.label, s.episodes.map((e) => e.seed)]),
      [['planner', [5, 6]], ['maac.safetensors', [5, 6]]]);
    assert.match(await other.textContent('#ff-summary'), /^done\. planner: 2 episodes.*; maac\.safetensors: 2 episodes/);
    const shot = join(OUT, 'side-by-side.png');
    await other.screenshot({ path: shot });
    if (process.env.UPDATE_SCREENSHOT) await copyFile(shot, join(ROOT, 'docs/images/side-by-side.png'));
    // Off again: one pane, and the link forgets policy2.
    await other.selectOption('#policy2', '');
    await other.waitForFunction(() => document.querySelector('#pane-b').hidden);
    assert.doesNotMatch(other.url(), /policy2/);
  });
});

test('on a tablet in portrait the panel goes below the view, and a tap selects a UAV', async () => {
  const tablet = await browser.newContext({ viewport: { width: 768, height: 1024 }, hasTouch: true, isMobile: true });
  const other = await tablet.newPage();
  const errors = [];
  other.on('pageerror', (e) => errors.push(String(e)));
  try {
    await other.goto(`${url}#seed=3&policy=planner&speed=0`);
    await other.waitForSelector('body[data-policy-ready=true]', { state: 'attached', timeout: 30_000 });
    const [view, panel] = await Promise.all(['#view', '#panel'].map((q) => other.locator(q).boundingBox()));
    assert.ok(panel.y >= view.y + view.height - 1, `the panel (y ${panel.y}) is below the view`);
    assert.ok(view.width >= 760 && panel.width >= 760, 'both full width');
    const at = await other.evaluate(() => window.fmaac.screenOf(0));
    await other.touchscreen.tap(at.x, at.y);
    await other.waitForFunction(() => document.querySelector('#selected').textContent.startsWith('UAV 0:'));
    // The knobs take a tap and typing as anywhere else.
    await other.tap('input[name=num_agents]');
    await other.fill('input[name=num_agents]', '4');
    await other.dispatchEvent('input[name=num_agents]', 'change');
    await other.waitForFunction(() => document.querySelector('#stat-uavs').textContent === '4');
    const shot = join(OUT, 'tablet.png');
    await other.screenshot({ path: shot });
    assert.deepEqual(errors, []);
  } finally {
    await tablet.close();
  }
});

test('the policy index.json marks as default drives the UAVs from the start', async () => {
  // A page of its own, served an index whose default entry is the golden
  // F-MAAC file of core's tests: the mechanism, whatever www/policies holds.
  const golden = await readFile(join(ROOT, 'core/tests/data/golden-fusion-v1.safetensors'));
  const other = await browser.newPage({ viewport: { width: 640, height: 360 } });
  const errors = [];
  other.on('pageerror', (e) => errors.push(String(e)));
  await other.route('**/policies/index.json', (r) => r.fulfill({ json: [
    { label: 'MLP', file: 'none.safetensors' },
    { label: 'golden F-MAAC', file: 'golden.safetensors', default: true },
  ] }));
  await other.route('**/policies/golden.safetensors', (r) => r.fulfill({ body: golden,
    contentType: 'application/octet-stream' }));
  try {
    await other.goto(url);
    await other.waitForFunction(() => document.querySelector('#policy-info').textContent.includes('training episodes'),
      null, { timeout: 30_000 });
    assert.equal(await other.inputValue('#policy'), 'file');
    assert.equal(await other.inputValue('#bundled'), 'golden.safetensors');
    assert.match(await other.textContent('#policy-info'), /^[^:]+: fmaac, (\d+ actors|1 shared actor)/);
    assert.deepEqual(errors, []);
  } finally {
    await other.close();
  }
});

test('a corrupt policy file shows an error and the simulation keeps running', async () => {
  const running = await page.inputValue('#policy');
  await page.setInputFiles('#policy-file', { name: 'broken.safetensors', mimeType: 'application/octet-stream',
    buffer: Buffer.from('this is not a policy file at all') });
  await page.waitForFunction(() => document.querySelector('#error').textContent.includes('Could not load broken'));
  const before = await stepCount();
  await page.waitForTimeout(500);
  assert.ok((await stepCount()) > before, 'still stepping');
  assert.equal(await page.inputValue('#policy'), running, 'the running policy stays');
});

test('frame budget: 5 UAVs at 1 step per frame, and 32 UAVs in real time', async () => {
  const setAgents = async (n) => {
    await page.fill('input[name=num_agents]', String(n));
    await page.dispatchEvent('input[name=num_agents]', 'change');
    await page.waitForFunction((k) => document.querySelector('#stat-uavs').textContent === String(k), n);
  };
  const settle = async () => {
    const f0 = (await page.evaluate(() => window.fmaac.timing())).frames;
    await page.waitForFunction((f) => window.fmaac.timing().frames > f + 60, f0, { timeout: 60_000 });
    return page.evaluate(() => window.fmaac.timing());
  };
  await setAgents(5);
  const five = await settle();
  figures.uavs5_frame_ms = five.frameMs;
  figures.uavs5_step_ms = five.stepMs;
  figures.uavs5_render_ms = five.renderMs;
  await setAgents(32);
  const many = await settle();
  figures.uavs32_frame_ms = many.frameMs;
  figures.uavs32_steps_per_sec = await page.evaluate(() => window.fmaac.stepsPerSecond(500));
  assert.ok(five.frameMs < 16, `5 UAVs: ${five.frameMs.toFixed(2)} ms per frame`);
  // Real time is 50 steps per simulated second.
  assert.ok(figures.uavs32_steps_per_sec >= 50, `32 UAVs: ${figures.uavs32_steps_per_sec.toFixed(0)} steps/s`);
  assert.deepEqual(consoleErrors, []);
});

test('the gzipped wasm is under 1 MB', async () => {
  const wasm = await readFile(join(WWW, 'pkg/fmaac_web_bg.wasm'));
  figures.wasm_bytes = wasm.length;
  figures.wasm_gzip_bytes = gzipSync(wasm, { level: 9 }).length;
  assert.ok(figures.wasm_gzip_bytes < 1_000_000, `${figures.wasm_gzip_bytes} bytes gzipped`);
});

test('each pane frames the whole map, alone and side by side', async () => {
  for (const map of [4, 13, 40]) {
    await withLink(`#map=${map}&buildings=0&speed=0`, async (other) => {
      const alone = await other.evaluate(() => window.fmaac.mapExtent());
      assert.ok(alone < 1 && alone > 0.8, `map ${map} alone: its corners reach ${alone.toFixed(3)} of the pane`);
    });
    // Half as wide: the camera moves back until the corners fit again.
    await withLink(`#map=${map}&buildings=0&speed=0&policy2=planner`, async (other) => {
      await other.waitForFunction(() => window.fmaac.second() !== null);
      await other.waitForTimeout(200);
      const side = await other.evaluate(() => window.fmaac.mapExtent());
      assert.ok(side < 1 && side > 0.8, `map ${map} side by side: its corners reach ${side.toFixed(3)} of each pane`);
    });
  }
});
