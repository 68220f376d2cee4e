// Pacing of the fast-forward worker: where the worker and the page share
// too few cores (2 here, with the GPU process drawing in software) the
// worker's full-speed loop takes the page's frames. The page measures its
// own frame rate and asks the worker to pause after each chunk of steps for
// `rest` times that chunk's duration: more while frames are slow, less
// (down to 0, full speed) while they are fast. Each window of `frames`
// frames moves `rest` one step.

import { makeFrameRate } from './frame-rate.js';

export function makePacer({ first = 1, low = 45, high = 55, frames = 8, max = 4, apply }) {
  let rest = first;
  const tick = makeFrameRate({
    frames,
    each(fps) {
      let next = rest;
      if (fps < low) next = Math.min(max, Math.max(0.25, rest * 1.5));
      else if (fps > high) next = rest / 2 < 0.2 ? 0 : rest / 2;
      if (next !== rest) {
        rest = next;
        apply(rest);
      }
    },
  });
  return {
    // Call once per frame with requestAnimationFrame's timestamp (ms).
    tick,
    get rest() {
      return rest;
    },
  };
}
