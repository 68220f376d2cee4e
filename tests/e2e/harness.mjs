// What the browser tests share: a static server for www/ and Debian's
// Chromium, headless, drawing with software GL.

import { createServer } from 'node:http';
import { readFile } from 'node:fs/promises';
import { extname, join, normalize, resolve } from 'node:path';
import { chromium } from 'playwright-core';

export const ROOT = resolve(import.meta.dirname, '../..');
export const WWW = join(ROOT, 'www');
export const OUT = join(ROOT, 'target-e2e');
const TYPES = { '.html': 'text/html', '.js': 'text/javascript', '.css': 'text/css', '.wasm': 'application/wasm',
  '.json': 'application/json', '.safetensors': 'application/octet-stream' };

// Serves www/ on a free port; resolves to the server and its URL.
export async function serve() {
  const server = createServer(async (req, res) => {
    const path = normalize(decodeURIComponent(new URL(req.url, 'http://x').pathname)).replace(/^(\.\.[/\\])+/, '');
    const file = join(WWW, path.endsWith('/') ? `${path}index.html` : path);
    try {
      const body = await readFile(file);
      res.writeHead(200, { 'content-type': TYPES[extname(file)] ?? 'application/octet-stream' });
      res.end(body);
    } catch {
      res.writeHead(404);
      res.end('not found');
    }
  });
  await new Promise((ok) => server.listen(0, '127.0.0.1', ok));
  return { server, url: `http://127.0.0.1:${server.address().port}/` };
}

export function launch() {
  return chromium.launch({
    executablePath: process.env.CHROMIUM ?? '/usr/bin/chromium',
    args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--disable-background-networking',
      '--disable-component-update', '--no-first-run', '--disable-sync', '--disable-dev-shm-usage'],
  });
}

// The trainer that `cargo test` built (scripts/test sets FMAAC_TRAINER).
export const TRAINER = process.env.FMAAC_TRAINER
  ?? join(process.env.CARGO_TARGET_DIR ?? join(ROOT, 'target'), 'debug/trainer');

// A fresh page of `browser` opened at `url` + `hash`, once its policy is
// chosen; `errors` collects the page's uncaught errors.
export async function openLink(browser, url, hash) {
  const page = await browser.newPage({ viewport: { width: 960, height: 540 } });
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  await page.goto(`${url}${hash}`);
  await page.waitForSelector('body[data-policy-ready=true]', { state: 'attached', timeout: 30_000 });
  return { page, errors };
}

// Frames per second of the page's own loop over `ms`.
export const frameRate = (page, ms) => page.evaluate((ms) => new Promise((done) => {
  const [t0, f0] = [performance.now(), window.fmaac.timing().frames];
  setTimeout(() => done((window.fmaac.timing().frames - f0) / ((performance.now() - t0) / 1000)), ms);
}), ms);

// Counts the page's own frames from now until the body's `data-KEY` reads
// `value`; resolves to the seconds that took and the frames per second
// the page drew meanwhile. Start it before the click that starts the work.
export const framesUntil = (page, key, value) => page.evaluate(([key, value]) => new Promise((done) => {
  const t0 = performance.now();
  const f0 = window.fmaac.timing().frames;
  const wait = () => {
    if (document.body.dataset[key] === value) {
      const seconds = (performance.now() - t0) / 1000;
      done({ seconds, fps: (window.fmaac.timing().frames - f0) / seconds });
    } else requestAnimationFrame(wait);
  };
  requestAnimationFrame(wait);
}), [key, value]);
