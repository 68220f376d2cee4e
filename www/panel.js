// The side panel's episode figures and Score chart, and each pane's
// overlay when two policies run side by side.

import { $ } from './messages.js';

export function showStats(pg, state) {
  const s = pg.stats();
  $('stat-uavs').textContent = pg.num_agents();
  $('stat-small').textContent = s.small;
  $('stat-big').textContent = s.big;
  $('stat-score').textContent = s.score.toFixed(1);
  $('stat-movement').textContent = `${s.movement.toFixed(0)} m`;
  $('stat-collisions').textContent = s.collisions;
  $('stat-efficiency').textContent = s.score_per_1000m.toFixed(2);
  $('stat-steps').textContent = `${s.steps} (episode ${s.episode})`;
  $('stat-frame').textContent = `${state.frameMs.toFixed(1)} ms`;
  const last = state.history[state.history.length - 1];
  if (!last || last.episode !== s.episode || s.steps - last.steps >= 25) {
    if (last && last.episode !== s.episode) state.history = [];
    let score2;
    if (state.second) {
      const s2 = state.second.stats();
      score2 = s2.score;
      s2.free();
    }
    state.history.push({ steps: s.steps, score: s.score, score2, episode: s.episode });
    drawChart(state.history);
  }
  s.free();
}

function drawChart(h) {
  const c = $('chart');
  const ctx = c.getContext('2d');
  ctx.clearRect(0, 0, c.width, c.height);
  if (h.length < 2) return;
  const two = h[h.length - 1].score2 !== undefined;
  const maxStep = Math.max(...h.map((p) => p.steps), 1);
  const maxScore = Math.max(...h.map((p) => Math.max(p.score, p.score2 ?? 0)), 1);
  const line = (key, colour) => {
    ctx.strokeStyle = colour;
    ctx.lineWidth = 2;
    ctx.beginPath();
    h.forEach((p, i) => {
      const x = (p.steps / maxStep) * (c.width - 8) + 4;
      const y = c.height - 4 - ((p[key] ?? 0) / maxScore) * (c.height - 18);
      if (i === 0) ctx.moveTo(x, y); else ctx.lineTo(x, y);
    });
    ctx.stroke();
  };
  line('score', '#4da3ff');
  if (two) line('score2', '#ffa94d');
  ctx.fillStyle = '#9aa4b2';
  ctx.font = '11px system-ui';
  const last = h[h.length - 1];
  const text = two ? `Score ${last.score.toFixed(1)} (left, blue) vs ${last.score2.toFixed(1)} (right, orange)`
    : `Score ${last.score.toFixed(1)}`;
  ctx.fillText(`${text} at step ${last.steps}`, 6, 13);
}

// One pane's overlay: who flies it, Score, big cargo and collisions.
export function paneStats(id, label, pg) {
  const s = pg.stats();
  $(id).textContent = `${label}: Score ${s.score.toFixed(1)} · big ${s.big} · collisions ${s.collisions}`;
  s.free();
}
