// Who flies: the left pane's policy (a built-in one, a bundled file or a
// file from disk) and the optional second pane, another policy in lockstep
// on the same world and seeds, seen through the same camera.

import { Playground } from './pkg/fmaac_web.js';
import { BUILT_IN, bundledFile } from './knobs.js';
import { $, messages, showError, showMessages } from './messages.js';
import { makeScene } from './scene.js';

// `page`: { pg, state, applied, link, restart, updateLink, envConfig }.
export function makePolicies(page) {
  const { pg, state, applied, link } = page;

  // The policy of the left pane as a link can name it: a bundled file or a
  // built-in one (a file from disk cannot travel), else undefined.
  const linkPolicy = () => {
    const name = pg.policy_name();
    if (name === 'file') return state.bundledFile ?? undefined;
    return Object.keys(BUILT_IN).find((k) => BUILT_IN[k] === name);
  };

  const loadBytes = (bytes, name, bundled = false) => {
    try {
      const info = JSON.parse(pg.load_policy(bytes));
      // Kept for the fast-forward worker, which loads its own copy.
      state.policyBytes = bytes;
      $('policy').querySelector('option[value=file]').disabled = false;
      $('policy').value = 'file';
      const evalText = info.eval ? `, eval Score ${info.eval.score_mean.toFixed(1)}` : '';
      const actorsText = info.actors === 1 ? '1 shared actor' : `${info.actors} actors`;
      const periodText = info.decision_period > 1 ? `, decides every ${info.decision_period} steps` : '';
      $('policy-info').textContent =
        `${name}: ${info.algorithm}, ${actorsText}, ${info.episodes} training episodes${periodText}${evalText}`;
      state.bundledFile = bundled ? name : undefined;
      if (!bundled) $('bundled').value = '';
      page.restart();
      showError('');
      return true;
    } catch (e) {
      showError(`Could not load ${name}: ${e.message ?? e}`);
      return false;
    } finally {
      page.updateLink();
    }
  };

  const loadBundled = async (file) => {
    const r = await fetch(`policies/${file}`);
    if (r.ok) return loadBytes(new Uint8Array(await r.arrayBuffer()), file, true);
    showError(`Could not fetch ${file}: HTTP ${r.status}`);
    return false;
  };

  // policies/index.json lists the bundled policy files; the one marked
  // `default` (the trained F-MAAC policy) drives the UAVs from the start,
  // unless the link names a policy: `planner`, `random` or a bundled file.
  const startPolicy = async () => {
    const list = await fetch('policies/index.json').then((r) => (r.ok ? r.json() : [])).catch(() => []);
    const files = Array.isArray(list) ? list : [];
    if (files.length > 0) {
      $('bundled').replaceChildren(new Option('(choose)', ''), ...files.map((p) => new Option(p.label, p.file)));
      $('policy2').append(...files.map((p) => new Option(p.label, p.file)));
    }
    state.bundledFiles = files;
    const wanted = link.values.policy;
    if (wanted && BUILT_IN[wanted]) {
      pg.set_policy(BUILT_IN[wanted]);
      $('policy').value = BUILT_IN[wanted];
      $('bundled').value = '';
      return;
    }
    const file = wanted && bundledFile(wanted, files);
    if (file) {
      $('bundled').value = file;
      if (await loadBundled(file)) return;
    } else if (wanted) {
      const names = ['planner', 'random', ...files.map((p) => p.file)].join(', ');
      messages.link.push(`policy "${wanted}" in the link is none of ${names}; using the default policy`);
      showMessages();
    }
    const first = files.find((p) => p.default);
    if (first) {
      $('bundled').value = first.file;
      await loadBundled(first.file);
    }
  };

  // The second pane's policy: `planner`, `random`, a bundled file or ''
  // (no second pane). Returns whether it could be set.
  const setSecond = async (name) => {
    try {
      if (!name) {
        state.second?.free();
        state.second = null;
        $('pane-b').hidden = true;
        return true;
      }
      let bytes = null;
      if (!BUILT_IN[name]) {
        const r = await fetch(`policies/${name}`);
        if (!r.ok) throw new Error(`HTTP ${r.status}`);
        bytes = new Uint8Array(await r.arrayBuffer());
      }
      const next = new Playground(JSON.stringify(page.envConfig()), applied.seed);
      if (bytes) next.load_policy(bytes);
      else next.set_policy(BUILT_IN[name]);
      state.secondBytes = bytes;
      next.set_sampling($('sample').checked);
      next.set_decision_period(Number($('k').value));
      state.second?.free();
      state.second = next;
      $('pane-b').hidden = false;
      if (state.view && !state.view2) {
        state.view2 = makeScene($('pane-b'), state.view.camera);
        if (state.quality) state.view2?.renderer.setPixelRatio(state.quality.ratio);
      }
      state.view?.resize();
      state.view2?.resize();
      state.view2?.setMap(next.map_size());
      page.restart();
      return true;
    } catch (e) {
      showError(`Could not compare with ${name}: ${e.message ?? e}`);
      return false;
    } finally {
      page.updateLink();
    }
  };

  // The policy controls: the built-in choice, a file from disk, a bundled
  // file, the second pane; then the link's policies.
  const install = () => {
    $('policy').addEventListener('change', () => {
      try {
        pg.set_policy($('policy').value);
        if ($('policy').value !== 'file') {
          state.bundledFile = undefined;
          $('bundled').value = '';
        }
        page.restart();
        showError('');
      } catch (e) {
        showError(e.message ?? e);
        $('policy').value = pg.policy_name();
      }
      page.updateLink();
    });
    $('policy-file').addEventListener('change', async () => {
      const file = $('policy-file').files[0];
      if (file) loadBytes(new Uint8Array(await file.arrayBuffer()), file.name);
    });
    $('policy2').addEventListener('change', async () => {
      if (!(await setSecond($('policy2').value))) $('policy2').value = '';
    });
    $('bundled').addEventListener('change', async () => {
      const file = $('bundled').value;
      if (file) await loadBundled(file);
    });
    startPolicy().then(async () => {
      const wanted = link.values.policy2;
      if (!wanted) return;
      const second = BUILT_IN[wanted] ? wanted : bundledFile(wanted, state.bundledFiles);
      if (second) {
        $('policy2').value = second;
        if (!(await setSecond(second))) $('policy2').value = '';
      } else {
        const names = ['planner', 'random', ...state.bundledFiles.map((p) => p.file)].join(', ');
        messages.link.push(`policy2 "${wanted}" in the link is none of ${names}; no second pane`);
        showMessages();
      }
    }).finally(() => {
      page.updateLink();
      document.body.dataset.policyReady = 'true';
    });
  };

  return { linkPolicy, install, loadBytes };
}
