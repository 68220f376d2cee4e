// Adaptive resolution: on a machine that draws slowly (software GL, an old
// laptop, a busy CPU) the views draw fewer pixels until the page is smooth
// again, and more once there is headroom, as drei's PerformanceMonitor
// does with its default bounds of 50 and 60 frames a second. Each window
// of `frames` frames moves the pixel ratio one step (x 0.75 or / 0.75)
// between `min` and `max`.

import { makeFrameRate } from './frame-rate.js';

export function makeGovernor({ max, min = 0.5, low = 50, high = 58, frames = 15, apply }) {
  let ratio = max;
  const tick = makeFrameRate({
    frames,
    each(fps) {
      const next = fps < low ? Math.max(min, ratio * 0.75) : fps > high ? Math.min(max, ratio / 0.75) : ratio;
      if (next !== ratio) {
        ratio = next;
        apply(ratio);
      }
    },
  });
  return {
    // Call once per frame with requestAnimationFrame's timestamp (ms).
    tick,
    get ratio() {
      return ratio;
    },
  };
}
