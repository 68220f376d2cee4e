// The Train panel's live chart: one row per metric (mean return, Score,
// big cargo, collisions). Episodes are binned into the chart's pixel
// columns: a column's band spans its episodes' lowest to highest value and
// a line follows the mean of the last `window` episodes, so a redraw costs
// the same few hundred strokes at episode 100 as at episode 10 000 (a dot
// per episode, drawn through software GL, took the page's frames).

const ROWS = [
  ['return', 'mean_episode_reward', '#4da3ff'],
  ['Score', 'score', '#7ee787'],
  ['big', 'big', '#ffa94d'],
  ['collisions', 'collisions', '#ff7b72'],
];
const LEFT = 62;

export function drawTraining(canvas, records, total, window = 50) {
  const ctx = canvas.getContext('2d');
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  const h = canvas.height / ROWS.length;
  const columns = canvas.width - LEFT - 2;
  const column = (i) => Math.floor((i / Math.max(total, 1)) * columns);
  ctx.font = '10px system-ui';
  ROWS.forEach(([name, key, colour], r) => {
    const top = r * h;
    // Per column: lowest, highest, and the running mean at its last episode.
    const bins = [];
    let sum = 0;
    records.forEach((e, i) => {
      const v = e[key];
      sum += v - (i >= window ? records[i - window][key] : 0);
      const c = column(i);
      const b = (bins[c] ??= { lo: v, hi: v, mean: 0 });
      b.lo = Math.min(b.lo, v);
      b.hi = Math.max(b.hi, v);
      b.mean = sum / Math.min(i + 1, window);
    });
    const filled = bins.map((b, c) => [c, b]).filter(([, b]) => b);
    const lo = Math.min(0, ...filled.map(([, b]) => b.lo));
    const hi = Math.max(lo + 1, ...filled.map(([, b]) => b.hi));
    const y = (v) => top + h - 3 - ((v - lo) / (hi - lo)) * (h - 8);
    ctx.globalAlpha = 0.3;
    ctx.fillStyle = colour;
    for (const [c, b] of filled) ctx.fillRect(LEFT + c, y(b.hi), 1, Math.max(1, y(b.lo) - y(b.hi)));
    ctx.globalAlpha = 1;
    ctx.strokeStyle = colour;
    ctx.beginPath();
    filled.forEach(([c, b], j) => (j === 0 ? ctx.moveTo(LEFT + c, y(b.mean)) : ctx.lineTo(LEFT + c, y(b.mean))));
    ctx.stroke();
    ctx.fillStyle = '#9aa4b2';
    const fmt = (v) => (Number.isInteger(v) ? String(v) : v.toFixed(1));
    ctx.fillText(name, 2, top + h / 2);
    ctx.fillText(`${fmt(lo)}..${fmt(hi)}`, 2, top + h / 2 + 11);
  });
}
