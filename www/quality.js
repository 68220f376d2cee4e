// Adaptive resolution: on a machine that draws slowly (software GL, an old
// laptop, a busy CPU) the views draw fewer pixels until the page is smooth
// again, and more once there is headroom, as drei's PerformanceMonitor
// does with its default bounds of 50 and 60 frames a second. Each window
// of `frames` frames moves the pixel ratio one step (x 0.75 or / 0.75)
// between `min` and `max`.

export function makeGovernor({ max, min = 0.5, low = 50, high = 58, frames = 15, apply }) {
  let ratio = max;
  let count = 0;
  let start = null;
  let last = null;
  return {
    // Call once per frame with requestAnimationFrame's timestamp (ms).
    tick(now) {
      // A gap (a hidden tab, a breakpoint) says nothing about drawing.
      if (last === null || now - last > 250) {
        start = now;
        count = 0;
      } else if (++count >= frames) {
        const fps = (count * 1000) / (now - start);
        const next = fps < low ? Math.max(min, ratio * 0.75) : fps > high ? Math.min(max, ratio / 0.75) : ratio;
        if (next !== ratio) {
          ratio = next;
          apply(ratio);
        }
        start = now;
        count = 0;
      }
      last = now;
    },
    get ratio() {
      return ratio;
    },
  };
}
