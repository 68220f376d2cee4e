// The fast-forward worker's pacer (www/pacer.js), without a browser: slow
// page frames make the worker rest longer after each chunk, fast ones let
// it run at full speed.

import { test } from 'node:test';
import assert from 'node:assert/strict';
import { makePacer } from '../../www/pacer.js';

// Feeds `n` frames at `fps` from time `t` and returns the time after them.
function run(pacer, fps, n, t = 0) {
  for (let i = 0; i < n; i++) pacer.tick(t + (i * 1000) / fps);
  return t + (n * 1000) / fps;
}

test('slow frames raise the rest step by step up to its cap, fast ones bring it to zero', () => {
  const applied = [];
  const p = makePacer({ apply: (r) => applied.push(r) });
  assert.equal(p.rest, 1, 'a run starts gently');
  let t = run(p, 25, 9);
  assert.deepEqual(applied, [1.5]);
  t = run(p, 25, 200, t);
  assert.equal(p.rest, 4, 'never above the cap');
  const raised = applied.length;
  t = run(p, 50, 200, t);
  assert.equal(applied.length, raised, 'between the bounds nothing moves');
  run(p, 60, 200, t);
  assert.equal(p.rest, 0, 'full speed once the page has frames to spare');
  assert.ok(applied.every((r, i) => i === 0 || r !== applied[i - 1]), 'only changes are sent');
});

test('from zero a slow window starts resting at a quarter', () => {
  const p = makePacer({ first: 0, apply: () => {} });
  run(p, 20, 9);
  assert.equal(p.rest, 0.25);
});

test('a pause between frames (a hidden tab) does not count as a slow frame', () => {
  const p = makePacer({ apply: () => {} });
  let t = run(p, 50, 5);
  t = run(p, 50, 5, t + 5000);
  run(p, 50, 5, t + 5000);
  assert.equal(p.rest, 1);
});
