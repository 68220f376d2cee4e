// The playground's knob table and links (www/knobs.js), without a browser.

import { test } from 'node:test';
import assert from 'node:assert/strict';
import { WORLD, bundledFile, check, formatHash, knobOfConfigError, parseHash, trainSettings } from '../../www/knobs.js';

const knob = (key) => WORLD.find((k) => k.key === key);

test('a knob accepts whole numbers in its range and names itself and the range otherwise', () => {
  assert.deepEqual(check(knob('buildings'), ' 7 '), { value: 7 });
  assert.deepEqual(check(knob('buildings'), '-1'), { error: 'Buildings must be a whole number from 0 to 100, not -1' });
  assert.deepEqual(check(knob('uavs'), '2.5'), { error: 'UAVs must be a whole number from 1 to 64, not "2.5"' });
  assert.deepEqual(check(knob('uavs'), ''), { error: 'UAVs must be a whole number from 1 to 64, not ""' });
  assert.deepEqual(check(knob('seed'), '4294967295'), { value: 4294967295 });
});

test('a link keeps its valid values and explains each invalid one', () => {
  const { values, problems } = parseHash('#uavs=banana&seed=3&policy=planner&speed=4&rays=2&colour=red');
  assert.deepEqual(values, { seed: 3, policy: 'planner', speed: 4 });
  assert.equal(problems.length, 3);
  assert.match(problems[0], /^UAVs must be a whole number from 1 to 64, not "banana" \(from the link\); using 5$/);
  assert.match(problems[1], /^Show ray-cast sensor must be a whole number from 0 to 1, not 2/);
  assert.match(problems[2], /"colour" in the link is not a knob/);
  assert.deepEqual(parseHash(''), { values: {}, problems: [] });
});

test('a formatted link parses back to the same state', () => {
  const state = { uavs: 8, buildings: 0, map: 9, small: 10, big: 20, steps: 500, seed: 42, speed: 3, sample: 1,
    rays: 0, k: 5, policy: 'fmaac.safetensors', policy2: 'planner' };
  const hash = formatHash(state);
  assert.equal(hash, '#uavs=8&buildings=0&map=9&small=10&big=20&steps=500&seed=42&speed=3&sample=1&rays=0&k=5'
    + '&policy=fmaac.safetensors&policy2=planner');
  assert.deepEqual(parseHash(hash), { values: state, problems: [] });
});

test("the environment's config errors are told with the knob's label", () => {
  const r = knobOfConfigError('invalid config: num_buildings does not fit: the map has 4 cells but 2 hubs, the '
    + 'buildings and one destination need 103');
  assert.equal(r.knob.key, 'buildings');
  assert.match(r.message, /^Buildings does not fit: the map has 4 cells/);
  assert.equal(knobOfConfigError('no policy file loaded'), null);
});

test('a link may name a bundled policy by its file, its stem or its label, in any case', () => {
  const files = [
    { label: 'F-MAAC (trained)', file: 'fmaac.safetensors', default: true },
    { label: 'MAAC (trained)', file: 'maac.safetensors' },
  ];
  for (const name of ['fmaac.safetensors', 'fmaac', 'FMAAC', ' F-MAAC (trained) ', 'f-maac (trained)']) {
    assert.equal(bundledFile(name, files), 'fmaac.safetensors', name);
  }
  assert.equal(bundledFile('maac', files), 'maac.safetensors');
  for (const name of ['f-maac', 'mappo', 'planner', '']) assert.equal(bundledFile(name, files), null, name);
});

test('the Train panel\'s settings travel in a link and become trainer train --set lines', () => {
  const hash = formatHash({ uavs: 5, train: 'mappo', tseed: 3, tcollision: 20, tset: 'mappo.entropy_coef = 0.05;envs = 16' });
  assert.equal(hash, '#uavs=5&train=mappo&tseed=3&tcollision=20&tset=mappo.entropy_coef+%3D+0.05%3Benvs+%3D+16');
  const { values, problems } = parseHash(hash);
  assert.deepEqual(problems, []);
  const lines = trainSettings(values, values.tset).split('\n');
  // The knobs (defaults where the link is silent), the price from the
  // first episode, then the link's own lines, last so that they win.
  assert.deepEqual(lines, ['env.num_agents = 2', 'env.map_size = 4', 'env.num_buildings = 0', 'env.episode_len = 200',
    'episodes = 1500', 'seed = 3', 'collision_penalty = 20', 'big_bonus = 20', 'collision_penalty_from = 0',
    'collision_penalty_ramp = 0', 'mappo.entropy_coef = 0.05', 'envs = 16']);
  // Without `train` the panel's keys stay out of the link.
  assert.equal(formatHash({ seed: 2, tseed: 3 }), '#seed=2');
  const bad = parseHash('#train=ppo&tuavs=9');
  assert.deepEqual(bad.values, {});
  assert.match(bad.problems[0], /train "ppo" in the link is none of the learners mappo, ippo/);
  assert.match(bad.problems[1], /Training UAVs must be a whole number from 1 to 5, not 9/);
});
