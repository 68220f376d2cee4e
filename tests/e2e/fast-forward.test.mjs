// Fast-forward end to end: whole episodes in the page's Web Worker give
// the Scores of `trainer eval` while the page in view keeps drawing;
// cancel stops a long run. The page is alone in
// its browser, as the tab one looks at is: headless Chromium throttles no
// page, so a second page animating beside it would take its frames (the
// other suite's page is its own browser, run before or after this file).
// Needs `scripts/build-web` first. Writes the measured figures to
// target-e2e/fast-forward.json.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { mkdir, writeFile } from 'node:fs/promises';
import { join } from 'node:path';
import { execFileSync } from 'node:child_process';
import { OUT, TRAINER, WWW, frameRate, framesUntil, launch, openLink, serve } from './harness.mjs';

let server, browser, url;
const figures = {};
// Episodes of the fast-forward: enough for its frame rate to be measured
// over several seconds (5 episodes took 0.8-1.5 s, and one slow second in
// a cold CI run drew 22 frames a second there where idle runs drew 31-37).
const EPISODES = 15;

before(async () => {
  ({ server, url } = await serve());
  browser = await launch();
  await mkdir(OUT, { recursive: true });
});

after(async () => {
  await writeFile(join(OUT, 'fast-forward.json'), JSON.stringify(figures, null, 2));
  console.log('measured', JSON.stringify(figures));
  await browser?.close();
  server?.close();
});

test('fast-forward plays episodes off the main thread with the Scores of trainer eval', async () => {
  const expected = JSON.parse(execFileSync(TRAINER, ['eval', '--policy', join(WWW, 'policies/maac.safetensors'),
    '--episodes', String(EPISODES), '--steps', '3000', '--seed', '3', '--json'], { encoding: 'utf8' })).per_episode;
  const { page, errors } = await openLink(browser, url, '#seed=3&steps=3000&speed=1&policy=maac.safetensors');
  try {
    await page.fill('#ff-episodes', String(EPISODES));
    // Two seconds for the resolution to settle (www/quality.js), then the
    // page's own rate as the baseline, with the worker already up.
    await page.waitForFunction(() => window.fmaac.timing().frames > 30);
    await page.waitForTimeout(2000);
    figures.page_fps_before_fast_forward = await frameRate(page, 2000);
    figures.pixel_ratio = await page.evaluate(() => window.fmaac.timing().pixelRatio);
    // Frames of the page's own loop while the worker plays.
    const probe = framesUntil(page, 'fastForward', 'done');
    await page.click('#ff-run');
    const { seconds, fps } = await probe;
    figures.fast_forward_seconds = seconds;
    figures.fast_forward_page_fps = fps;
    const got = await page.evaluate(() => window.fmaac.fastForward());
    assert.equal(got.length, 1, 'one pane, one series');
    assert.deepEqual(got[0].episodes.map((e) => [e.seed, e.score, e.big, e.collisions]),
      expected.map((e) => [e.seed, e.score, e.big, e.collisions]));
    assert.ok(expected.some((e) => e.score > 0), 'the policy delivers something');
    assert.match(await page.textContent('#ff-summary'), new RegExp(`^done\\. maac\\.safetensors: ${EPISODES} episodes, mean Score`));
    // Unpaced, the worker took a core and the page drew 30-37 frames a
    // second on the 2-core CI machine; www/pacer.js rests the worker while
    // the page's frames are slow (about 45 there, the run twice as long).
    // The floor is the 30 frames a second, or 70% of the page's
    // own rate where the host draws the page alone at under 43: a slow
    // host's CI drew 19.9 before and 17.3 during (87%).
    const floor = Math.min(30, 0.7 * figures.page_fps_before_fast_forward);
    assert.ok(fps >= floor, `the page drew ${fps.toFixed(1)} frames a second during a ${seconds.toFixed(2)} s fast-forward, `
      + `under ${floor.toFixed(1)} (it drew ${figures.page_fps_before_fast_forward.toFixed(1)} before)`);
    // Cancel stops a long run early.
    await page.fill('#ff-episodes', '1000');
    await page.click('#ff-run');
    await page.waitForFunction(() => document.querySelector('#ff-progress').value > 0);
    await page.click('#ff-cancel');
    await page.waitForFunction(() => document.body.dataset.fastForward === 'done');
    assert.match(await page.textContent('#ff-summary'), /^cancelled\. maac\.safetensors: \d+ episodes/);
    assert.deepEqual(errors, []);
  } finally {
    await page.close();
  }
});
