// The panel of the selected UAV: its action probabilities, its return and
// event log, and what it senses (every observation float as a bar).

const $ = (id) => document.getElementById(id);
const ACTIONS = ['hover', '+z fwd', '-z back', '+x right', '-x left', 'up', 'down'];

// The selected UAV's action probabilities, as bars.
export function showProbs(pg, memory, i) {
  if (i < 0 || i >= pg.num_agents()) {
    $('probs').replaceChildren();
    return;
  }
  const p = new Float32Array(memory.buffer, pg.probs_ptr(), pg.num_agents() * 7).slice(i * 7, i * 7 + 7);
  const chosen = pg.actions()[i];
  $('selected').textContent = `UAV ${i}: next action "${ACTIONS[chosen]}"`;
  $('probs').replaceChildren(...ACTIONS.map((name, a) => {
    const row = document.createElement('div');
    row.className = 'bar' + (a === chosen ? ' chosen' : '');
    const fill = document.createElement('div');
    fill.className = 'fill';
    fill.style.width = `${(p[a] * 100).toFixed(1)}%`;
    const holder = document.createElement('div');
    holder.append(fill);
    const label = document.createElement('span');
    label.textContent = name;
    const value = document.createElement('span');
    value.textContent = p[a].toFixed(2);
    row.append(label, holder, value);
    return row;
  }));
}

// Keys of a hand-flown UAV, and the action (index) each asks for.
export const KEYS = { w: 1, arrowup: 1, s: 2, arrowdown: 2, d: 3, arrowright: 3, a: 4, arrowleft: 4, e: 5, q: 6 };

// The selected UAV's events in words, newest first.
export function describe(e, selected) {
  switch (e.type) {
    case 'collision': return e.with.uav !== undefined ? `hit UAV ${e.with.uav}` : 'hit a building';
    case 'small_picked_up': return 'picked up small cargo';
    case 'big_first_holder': return 'holds big cargo, waits for a partner';
    case 'big_paired': return `carries big cargo with UAV ${e.first === selected ? e.second : e.first}`;
    case 'small_delivered': return 'delivered small cargo';
    case 'big_delivered': return 'delivered big cargo';
    case 'lone_drop': return 'strayed from its big cargo and dropped it';
    case 'pair_drop': return 'the pair separated and dropped its big cargo';
    default: return e.type;
  }
}

// Its return, and its event log in words, newest first.
let logText = '';
export function showEvents(pg, i) {
  if (i < 0 || i >= pg.num_agents()) {
    $('events').replaceChildren();
    $('uav-return').textContent = '';
    return;
  }
  // A rebuild with fewer UAVs may have ended the hand flight.
  if ($('pilot').checked && pg.pilot() < 0) $('pilot').checked = false;
  $('uav-return').textContent = `UAV ${i}'s return this episode: ${pg.uav_return(i).toFixed(1)}`
    + (pg.pilot() === i ? ' (flown by you)' : '');
  const log = pg.event_log();
  if (log === logText) return;
  logText = log;
  $('events').replaceChildren(...JSON.parse(log).reverse().slice(0, 30).map((l) => {
    const li = document.createElement('li');
    const sign = l.reward >= 0 ? '+' : '';
    li.textContent = `step ${l.step}: ${describe(l.event, i)} (${sign}${l.reward.toFixed(1)})`;
    if (l.reward < 0) li.className = 'bad';
    return li;
  }));
}

// What the selected UAV senses: its observation, float by float, as the
// policy reads it, grouped by sensor (ray-cast, INS, RADAR). The rows are
// built once per UAV count and sensor layout and updated every frame.
const senses = { key: '', rows: [], scale: [] };

function buildSenses(pg) {
  const names = pg.obs_names();
  const spans = pg.sensor_spans();
  const bounds = pg.obs_bounds();
  const d = names.length;
  // A bar is full at the float's largest magnitude; unbounded floats
  // (velocities in world units) at 1.
  senses.scale = names.map((_, i) => {
    const m = Math.max(Math.abs(bounds[i]), Math.abs(bounds[d + i]));
    return Number.isFinite(m) && m > 0 ? m : 1;
  });
  senses.rows = [];
  const groups = [['Ray-cast', spans[0], spans[1]], ['INS', spans[2], spans[3]], ['RADAR', spans[4], spans[5]]];
  $('senses').replaceChildren(...groups.map(([title, start, len]) => {
    const group = document.createElement('details');
    group.open = true;
    const summary = document.createElement('summary');
    summary.textContent = `${title} (${len})`;
    group.append(summary);
    for (let i = start; i < start + len; i++) {
      const row = document.createElement('div');
      row.className = 'sense';
      row.dataset.index = String(i);
      const label = document.createElement('span');
      label.textContent = names[i];
      const holder = document.createElement('div');
      const fill = document.createElement('div');
      fill.className = 'fill';
      holder.append(fill);
      const value = document.createElement('span');
      row.append(label, holder, value);
      group.append(row);
      senses.rows.push({ row, fill, value });
    }
    return group;
  }));
}

export function showSenses(pg, memory, i) {
  if (i < 0 || i >= pg.num_agents()) {
    if (senses.key) $('senses').replaceChildren();
    senses.key = '';
    return;
  }
  const d = pg.obs_dim();
  const key = `${pg.num_agents()}/${d}/${pg.map_size()}/${pg.policy_name()}`;
  if (key !== senses.key) {
    buildSenses(pg);
    senses.key = key;
  }
  const obs = new Float32Array(memory.buffer, pg.observations_ptr(), pg.num_agents() * d).subarray(i * d, i * d + d);
  senses.rows.forEach(({ row, fill, value }, k) => {
    const v = obs[k];
    row.dataset.value = String(v);
    fill.style.width = `${Math.min(Math.abs(v) / senses.scale[k], 1) * 100}%`;
    fill.classList.toggle('neg', v < 0);
    value.textContent = v.toFixed(2);
  });
}
