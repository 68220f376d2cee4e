// The page's knobs and the link that holds them: what each is called in
// the URL hash, its valid range, and how a value is checked. Pure functions
// with no DOM, so node's test runner checks them directly
// (tests/e2e/knobs.test.mjs) and the page and its links agree by
// construction.

// World knobs: `key` is the name in the link, `field` the EnvConfig field
// (or `seed`), `label` the name on the page. The ranges are the form's.
export const WORLD = [
  { key: 'uavs', field: 'num_agents', label: 'UAVs', min: 1, max: 64, def: 5 },
  { key: 'buildings', field: 'num_buildings', label: 'Buildings', min: 0, max: 100, def: 3 },
  { key: 'map', field: 'map_size', label: 'Map size', min: 2, max: 40, def: 13 },
  { key: 'small', field: 'max_small', label: 'Max small cargo', min: 0, max: 1000, def: 100 },
  { key: 'big', field: 'max_big', label: 'Max big cargo', min: 0, max: 1000, def: 100 },
  { key: 'steps', field: 'episode_len', label: 'Episode steps', min: 1, max: 100000, def: 3000 },
  { key: 'seed', field: 'seed', label: 'Seed', min: 0, max: 4294967295, def: 1 },
];

// Run knobs that are not part of the world.
export const RUN = [
  { key: 'speed', label: 'Steps per frame', min: 0, max: 50, def: 1 },
  { key: 'sample', label: 'Sample actions', min: 0, max: 1, def: 0 },
  { key: 'rays', label: 'Show ray-cast sensor', min: 0, max: 1, def: 0 },
  { key: 'k', label: 'Decision period', min: 0, max: 50, def: 0 },
];

// The Train panel's knobs: `key` in the link, `set` the key of the run's
// config (`trainer train --set`) it sets, `label` on the page. A link that
// names `train` (a learner) opens the panel with these filled in, so a
// teacher can share a lesson's settings.
export const TRAIN = [
  { key: 'tuavs', set: 'env.num_agents', label: 'Training UAVs', min: 1, max: 5, def: 2 },
  { key: 'tmap', set: 'env.map_size', label: 'Training map size', min: 2, max: 13, def: 4 },
  { key: 'tbuildings', set: 'env.num_buildings', label: 'Training buildings', min: 0, max: 20, def: 0 },
  { key: 'tsteps', set: 'env.episode_len', label: 'Training episode steps', min: 20, max: 3000, def: 200 },
  { key: 'tepisodes', set: 'episodes', label: 'Training episodes', min: 1, max: 100000, def: 1500 },
  { key: 'tseed', set: 'seed', label: 'Training seed', min: 0, max: 4294967295, def: 1 },
  { key: 'tcollision', set: 'collision_penalty', label: 'Collision price', min: 0, max: 1000, def: 0 },
  { key: 'tbonus', set: 'big_bonus', label: 'Big-cargo bonus', min: 0, max: 1000, def: 20 },
  { key: 'treplay', label: 'Show the policy every', min: 1, max: 100, def: 4 },
];
// The learners the Train panel offers, in its order (`train` in a link).
export const LEARNERS = ['mappo', 'ippo', 'maac', 'fmaac', 'maddpg', 'ddpg'];

// The settings of a page's run, as `trainer train --set` lines: the
// knobs' (`values` by link key, the defaults for the rest), the collision
// price from the first episode, then `extra` (the panel's own lines, which
// come last and so win).
export function trainSettings(values, extra = '') {
  const lines = TRAIN.filter((k) => k.set).map((k) => `${k.set} = ${values[k.key] ?? k.def}`);
  lines.push('collision_penalty_from = 0', 'collision_penalty_ramp = 0');
  const own = String(extra).split(/\r?\n|;/).map((l) => l.trim()).filter((l) => l && !l.startsWith('#'));
  return [...lines, ...own].join('\n');
}

// Who flies (when the link names no policy: the bundled default), and who
// flies the second pane (none: no second pane). Values: `planner`,
// `random` or a bundled file (see `bundledFile`).
export const POLICY_KEYS = ['policy', 'policy2'];
// Names of the built-in drivers in links, and the page's names for them.
export const BUILT_IN = { planner: 'planner', random: 'random' };

// The bundled file a link's policy name means: the file itself
// ("fmaac.safetensors"), its stem ("fmaac") or its label ("F-MAAC (trained)"),
// ignoring case; `files` are policies/index.json's entries. Returns the
// file name, or null when none matches.
export function bundledFile(name, files) {
  const want = String(name).trim().toLowerCase();
  const stem = (file) => file.replace(/\.safetensors$/i, '').toLowerCase();
  const hit = files.find((p) => p.file.toLowerCase() === want)
    ?? files.find((p) => stem(p.file) === want)
    ?? files.find((p) => String(p.label ?? '').toLowerCase() === want);
  return hit ? hit.file : null;
}

const byField = new Map(WORLD.map((k) => [k.field, k]));

// Checks one knob's text. Returns { value } or { error } in the page's
// words: the knob's label and its valid range.
export function check(knob, text) {
  const s = String(text).trim();
  const range = `a whole number from ${knob.min} to ${knob.max}`;
  if (!/^-?\d+$/.test(s)) return { error: `${knob.label} must be ${range}, not "${s}"` };
  const value = Number(s);
  if (value < knob.min || value > knob.max) return { error: `${knob.label} must be ${range}, not ${s}` };
  return { value };
}

// The knob a message of the environment's config check is about: its
// messages start with the EnvConfig field they reject ("num_buildings does
// not fit: ..."). Returns { knob, message } with the field named by its
// label, or null when no knob is named.
export function knobOfConfigError(message) {
  const text = String(message).replace(/^invalid config:\s*/, '');
  const field = text.match(/^([a-z_]+)\b/)?.[1];
  const knob = field && byField.get(field);
  return knob ? { knob, message: `${knob.label}${text.slice(field.length)}` } : null;
}

// Reads a link's hash ("#uavs=8&seed=3&policy=planner"). Every value that
// is not valid is left out of `values` and explained in `problems`, so the
// page runs on the defaults for those.
export function parseHash(hash) {
  const params = new URLSearchParams(String(hash).replace(/^#/, ''));
  const values = {};
  const problems = [];
  const known = new Map([...WORLD, ...RUN, ...TRAIN].map((k) => [k.key, k]));
  for (const [key, text] of params) {
    if (POLICY_KEYS.includes(key)) {
      if (text.trim() === '') problems.push(`${key} in the link is empty; ignored`);
      else values[key] = text.trim();
      continue;
    }
    if (key === 'train') {
      if (LEARNERS.includes(text.trim())) values.train = text.trim();
      else problems.push(`train "${text}" in the link is none of the learners ${LEARNERS.join(', ')}; using mappo`);
      continue;
    }
    if (key === 'tset') {
      values.tset = text;
      continue;
    }
    const knob = known.get(key);
    if (!knob) {
      problems.push(`"${key}" in the link is not a knob of this page; ignored`);
      continue;
    }
    const r = check(knob, text);
    if (r.error) problems.push(`${r.error} (from the link); using ${knob.def}`);
    else values[key] = r.value;
  }
  return { values, problems };
}

// The hash of a page state: { uavs, ..., seed, speed, sample, rays, policy,
// policy2 }, and the Train panel's { train, tuavs, ..., tset } when
// `train` names a learner.
// Keys keep the table's order so equal states give equal links.
export function formatHash(state) {
  const params = new URLSearchParams();
  for (const k of [...WORLD, ...RUN]) {
    if (state[k.key] !== undefined) params.set(k.key, String(state[k.key]));
  }
  for (const key of POLICY_KEYS) {
    if (state[key]) params.set(key, state[key]);
  }
  if (state.train) {
    params.set('train', state.train);
    for (const k of TRAIN) {
      if (state[k.key] !== undefined) params.set(k.key, String(state[k.key]));
    }
    if (state.tset) params.set('tset', state.tset);
  }
  return `#${params.toString()}`;
}
