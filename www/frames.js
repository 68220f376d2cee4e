// The frame loop: step both panes, copy their buffers into the scenes,
// render, update the panel, and keep the timings the page reports.

import { $, showError } from './messages.js';
import { paneStats, showStats } from './panel.js';
import { copyFrame } from './scene.js';
import { showEvents, showProbs, showSenses } from './uav-panel.js';

// `page`: { pg, memory, state, showPeriod, paneLabel }.
export function startFrames(page) {
  const { pg, memory, state } = page;
  const frame = (now) => {
    state.quality.tick(now);
    const t0 = performance.now();
    const steps = state.paused ? (state.stepOnce ? 1 : 0) : Number($('speed').value);
    state.stepOnce = false;
    if (steps > 0) {
      pg.step(steps);
      state.second?.step(steps);
    }
    if (state.period !== pg.decision_period()) {
      state.period = pg.decision_period();
      page.showPeriod();
    }
    const policyError = pg.policy_error();
    if (policyError && policyError !== state.policyError) showError(policyError);
    state.policyError = policyError;
    const t1 = performance.now();
    const { view, view2 } = state;
    if (view) {
      copyFrame(view, pg, memory, { selected: state.selected, showRays: state.showRays });
      view.renderer.render(view.scene, view.camera);
    }
    if (view2 && state.second) {
      copyFrame(view2, state.second, memory, { showRays: state.showRays });
      view2.renderer.render(view2.scene, view2.camera);
    }
    if (state.second) {
      paneStats('pane-a-stats', page.paneLabel(), pg);
      paneStats('pane-b-stats', $('policy2').value, state.second);
    } else {
      $('pane-a-stats').textContent = '';
    }
    const t2 = performance.now();
    showStats(pg, state);
    showProbs(pg, memory, state.selected);
    showSenses(pg, memory, state.selected);
    showEvents(pg, state.selected);
    const t3 = performance.now();
    const k = state.frames < 30 ? 1 / (state.frames + 1) : 1 / 30;
    state.stepMs += (t1 - t0 - state.stepMs) * k;
    state.renderMs += (t2 - t1 - state.renderMs) * k;
    state.frameMs += (t3 - t0 - state.frameMs) * k;
    state.frames++;
    requestAnimationFrame(frame);
  };
  requestAnimationFrame(frame);
}
