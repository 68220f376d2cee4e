// The adaptive-resolution governor (www/quality.js), without a browser:
// frames at a given rate move the pixel ratio the way its bounds say.

import { test } from 'node:test';
import assert from 'node:assert/strict';
import { makeGovernor } from '../../www/quality.js';

// Feeds `n` frames at `fps` from time `t` and returns the time after them.
function run(governor, fps, n, t = 0) {
  for (let i = 0; i < n; i++) governor.tick(t + (i * 1000) / fps);
  return t + (n * 1000) / fps;
}

test('slow frames lower the pixel ratio step by step down to its floor, fast ones raise it back', () => {
  const applied = [];
  const g = makeGovernor({ max: 1, apply: (r) => applied.push(r) });
  let t = run(g, 20, 16);
  assert.deepEqual(applied, [0.75]);
  t = run(g, 20, 300, t);
  assert.equal(g.ratio, 0.5, 'never below the floor');
  assert.equal(applied.at(-1), 0.5);
  const lowered = applied.length;
  t = run(g, 55, 300, t);
  assert.equal(applied.length, lowered, 'between the bounds nothing moves');
  run(g, 60, 300, t);
  assert.equal(g.ratio, 1, 'never above the device ratio');
});

test('a pause between frames (a hidden tab) does not count as a slow frame', () => {
  const g = makeGovernor({ max: 1, apply: () => {} });
  let t = run(g, 60, 20);
  t = run(g, 60, 20, t + 5000);
  run(g, 60, 20, t + 5000);
  assert.equal(g.ratio, 1);
});
