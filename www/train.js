// The Train panel: a run of the Rust learners in a Web Worker
// (train-worker.js, which loads the learners' own wasm module the first
// time the panel opens), a live chart of its episodes, the scene flying
// the policy as it learns, an evaluation against random play and every
// constant action, and the policy file and config to take away.

import { LEARNERS, TRAIN, check, trainSettings } from './knobs.js';
import { $, messages, showMessages } from './messages.js';
import { makePacer } from './pacer.js';
import { drawTraining } from './train-chart.js';

// The learning test's evaluation (trainer/tests/learning.rs): 40 layouts
// from seed 10 000, none of them a training episode's.
const EVAL = { episodes: 40, seed: 10000 };

const field = (k) => $('train-form').elements[k.key];

// `page`: { showWorld(env), loadPolicy(bytes, label), updateLink() }.
export function makeTrainPanel(page) {
  let worker = null;
  const run = { state: 'idle', records: [], total: 0, seconds: 0, toml: '', env: null, evaluation: null,
    algo: 'mappo', settings: '' };
  // The learner's default settings (train-worker.js fills them in), and
  // whether the text in the box is still exactly those.
  let defaults = '';

  const ensureWorker = () => {
    if (worker) return worker;
    worker = new Worker(new URL('./train-worker.js', import.meta.url), { type: 'module' });
    worker.onmessage = ({ data }) => onMessage(data);
    worker.onerror = (e) => stop(`training failed: ${e.message}`);
    worker.postMessage({ defaults: $('train-algo').value });
    return worker;
  };

  const status = (text) => { $('train-status').textContent = text; };
  const buttons = () => {
    const s = run.state;
    $('train-start').disabled = s === 'running' || s === 'paused';
    $('train-pause').disabled = !(s === 'running' || s === 'paused');
    $('train-pause').textContent = s === 'paused' ? 'Resume' : 'Pause';
    $('train-reset').disabled = s === 'idle';
    for (const id of ['train-eval', 'train-save', 'train-save-config']) $(id).disabled = s === 'idle';
    document.body.dataset.training = s;
  };
  const stop = (text) => {
    run.state = run.records.length ? 'finished' : 'idle';
    status(text);
    buttons();
  };

  // The knobs' values by link key; a knob that is not valid is marked and
  // stops the start.
  const knobValues = () => {
    const values = {};
    let ok = true;
    for (const k of TRAIN) {
      const r = check(k, field(k).value);
      field(k).classList.toggle('invalid', Boolean(r.error));
      if (r.error) {
        messages.knobs.set(k.key, r.error);
        ok = false;
      } else {
        messages.knobs.delete(k.key);
        values[k.key] = r.value;
      }
    }
    showMessages();
    return ok ? values : null;
  };

  // What the link holds of the panel: the learner, the knobs, and the
  // lines of the box that differ from the learner's defaults.
  const linkValues = () => {
    if ($('train').open === false && run.state === 'idle') return {};
    const values = { train: $('train-algo').value };
    for (const k of TRAIN) {
      const r = check(k, field(k).value);
      if (!r.error && r.value !== k.def) values[k.key] = r.value;
    }
    const own = new Set(defaults.split('\n'));
    const changed = $('train-more').value.split('\n').map((l) => l.trim()).filter((l) => l && !own.has(l));
    if (changed.length) values.tset = changed.join(';');
    return values;
  };

  const start = () => {
    const values = knobValues();
    if (!values) return;
    run.algo = $('train-algo').value;
    run.settings = trainSettings(values, $('train-more').value);
    Object.assign(run, { state: 'running', records: [], total: values.tepisodes, seconds: 0, evaluation: null });
    $('train-eval-out').textContent = '';
    status('loading the learners...');
    buttons();
    ensureWorker().postMessage({ start: { algo: run.algo, settings: run.settings, replayEvery: values.treplay,
      rest: pacer.rest } });
    page.updateLink();
  };

  const onMessage = (data) => {
    if (data.defaults !== undefined) {
      const untouched = $('train-more').value.trim() === '' || $('train-more').value === defaults;
      defaults = data.defaults;
      if (untouched) $('train-more').value = defaults + (data.extra ? `\n${data.extra}` : '');
    }
    if (data.started) {
      run.toml = data.started.toml;
      run.env = JSON.parse(data.started.env);
      run.total = data.started.total;
      page.showWorld(run.env);
    }
    if (data.records) {
      run.records.push(...data.records);
      run.seconds = data.seconds;
      $('train-progress').value = data.episodes / run.total;
      const last = data.records.at(-1);
      status(`episode ${data.episodes} of ${run.total}, ${run.seconds.toFixed(0)} s of training; `
        + `last: return ${last.mean_episode_reward.toFixed(1)}, Score ${last.score}, big ${last.big}, `
        + `collisions ${last.collisions}`);
      drawTraining($('train-chart'), run.records, run.total);
    }
    if (data.policy && $('train-show').checked) {
      page.loadPolicy(data.policy.bytes, `training run, episode ${data.policy.episodes}`);
    }
    if (data.paused) {
      run.state = 'paused';
      status(`paused at episode ${data.paused.episodes}: Resume goes on, Reset starts over`);
      buttons();
    }
    if (data.finished) {
      run.done = `done: ${run.total} episodes in ${data.finished.seconds.toFixed(1)} s of training`;
      stop(`${run.done}; evaluating...`);
      worker.postMessage({ evaluate: EVAL });
    }
    if (data.evaluation) showEvaluation(data.evaluation);
    if (data.saved) save(data.saved);
    if (data.error) stop(`training failed: ${data.error}`);
  };

  const showEvaluation = (ev) => {
    run.evaluation = ev;
    if (run.state === 'finished') status(run.done);
    const sum = (eps) => {
      const r = eps.map((e) => e.mean_return).sort((a, b) => a - b);
      const n = r.length;
      const mean = (key) => eps.reduce((a, e) => a + e[key], 0) / n;
      return { mean: mean('mean_return'), median: (r[(n - 1) >> 1] + r[n >> 1]) / 2, score: mean('score'),
        big: mean('big'), collisions: mean('collisions') };
    };
    const rows = [['trained', sum(ev.trained)], ['random', sum(ev.random)],
      ...Object.entries(ev.constants).map(([a, eps]) => [`always ${a}`, sum(eps)])];
    const best = rows.slice(2).reduce((b, r) => (r[1].mean > b[1].mean ? r : b));
    const line = ([name, s]) => `${name}: return ${s.mean.toFixed(2)} (median ${s.median.toFixed(2)}), `
      + `Score ${s.score.toFixed(2)}, big ${s.big.toFixed(2)}, collisions ${s.collisions.toFixed(2)}`;
    $('train-eval-out').textContent = `After ${ev.atEpisode} episodes, greedy, on ${ev.episodes} layouts from seed `
      + `${ev.seed} that training never saw:\n${[rows[0], rows[1], best].map(line).join('\n')}\n(best constant action shown)`;
    document.body.dataset.trainEval = String(ev.atEpisode);
  };

  const download = (bytes, name, type) => {
    const a = document.createElement('a');
    a.href = URL.createObjectURL(new Blob([bytes], { type }));
    a.download = name;
    a.click();
    setTimeout(() => URL.revokeObjectURL(a.href), 1000);
  };
  let wantConfig = false;
  const save = ({ bytes, toml, episodes }) => {
    const seed = run.toml.match(/^seed = (\d+)$/m)?.[1] ?? 'x';
    const stem = `fmaac-page-${run.algo}-s${seed}-e${episodes}`;
    if (wantConfig) download(toml, `${stem}.toml`, 'application/toml');
    else download(bytes, `${stem}.safetensors`, 'application/octet-stream');
  };

  // The page's frames set how long the worker rests after each batch
  // (pacer.js), as for fast-forward but aiming a little lower, over the
  // floor of 30 frames a second: on 2 cores the page drew 35-40 frames a
  // second while a run took one and a half times its training time. The
  // rest stops at twice a batch's time, so a host that draws slowly even
  // alone still trains. A hidden page lets it run flat out.
  const pacer = makePacer({ low: 38, high: 46, max: 2,
    apply: (rest) => worker && !document.hidden && worker.postMessage({ rest }) });
  const pace = (now) => {
    if (run.state === 'running') pacer.tick(now);
    requestAnimationFrame(pace);
  };
  document.addEventListener('visibilitychange', () => worker?.postMessage({ rest: document.hidden ? 0 : pacer.rest }));

  const install = (link) => {
    $('train-algo').replaceChildren(...LEARNERS.map((a) => new Option(a.toUpperCase().replace('FMAAC', 'F-MAAC'), a)));
    for (const k of TRAIN) field(k).value = String(link.values[k.key] ?? k.def);
    if (link.values.train) {
      $('train-algo').value = link.values.train;
      $('train').open = true;
    }
    const extra = link.values.tset ? link.values.tset.split(';').join('\n') : '';
    // The module loads when the panel first opens, not with the page.
    const opened = () => {
      if (!$('train').open) return;
      ensureWorker();
      page.updateLink();
    };
    $('train').addEventListener('toggle', opened);
    if ($('train').open) {
      ensureWorker();
      worker.postMessage({ defaults: link.values.train, extra });
    }
    $('train-algo').addEventListener('change', () => {
      $('train-more').value = '';
      worker?.postMessage({ defaults: $('train-algo').value });
      page.updateLink();
    });
    $('train-form').addEventListener('change', () => page.updateLink());
    $('train-form').addEventListener('submit', (e) => { e.preventDefault(); start(); });
    $('train-start').addEventListener('click', start);
    $('train-pause').addEventListener('click', () => {
      if (run.state === 'running') {
        worker.postMessage({ pause: true });
        status('pausing after this batch...');
      } else if (run.state === 'paused') {
        run.state = 'running';
        buttons();
        worker.postMessage({ resume: true });
      }
    });
    $('train-reset').addEventListener('click', () => {
      // A new worker: the old run stops where it is, whatever it is doing.
      worker?.terminate();
      worker = null;
      Object.assign(run, { state: 'idle', records: [], evaluation: null });
      drawTraining($('train-chart'), [], 1);
      $('train-progress').value = 0;
      $('train-eval-out').textContent = '';
      status('');
      buttons();
      if ($('train').open) ensureWorker();
    });
    $('train-eval').addEventListener('click', () => {
      $('train-eval-out').textContent = 'evaluating...';
      worker.postMessage({ evaluate: EVAL });
    });
    $('train-save').addEventListener('click', () => { wantConfig = false; worker.postMessage({ save: true }); });
    $('train-save-config').addEventListener('click', () => { wantConfig = true; worker.postMessage({ save: true }); });
    buttons();
    requestAnimationFrame(pace);
  };

  return { install, linkValues, run };
}
