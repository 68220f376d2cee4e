// The page's frame rate in windows of `frames` frames, for the views that
// adapt to it (quality.js, pacer.js): `each(fps)` is called once per
// window. A gap of over 250 ms between frames (a hidden tab, a breakpoint)
// says nothing about drawing, so it starts a new window.

export function makeFrameRate({ frames, each }) {
  let count = 0;
  let start = null;
  let last = null;
  // Call once per frame with requestAnimationFrame's timestamp (ms).
  return (now) => {
    if (last === null || now - last > 250) {
      start = now;
      count = 0;
    } else if (++count >= frames) {
      each((count * 1000) / (now - start));
      start = now;
      count = 0;
    }
    last = now;
  };
}
