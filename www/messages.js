// What the page has to say, and the world its knobs ask for. Messages come
// by source: the knobs' own errors (one per knob, until it is mended), what
// a link got wrong (until the next change), and the last other error.

import { WORLD, check } from './knobs.js';

export const $ = (id) => document.getElementById(id);

export const messages = { knobs: new Map(), link: [], other: '' };

export function showMessages() {
  const all = [...messages.knobs.values(), ...messages.link, messages.other].filter(Boolean);
  $('error').textContent = all.join('\n');
}

export function showError(message) {
  messages.other = message ? String(message) : '';
  showMessages();
}

export const knobInput = (knob) => $('world').elements[knob.field];

export function markKnob(knob, message) {
  const input = knobInput(knob);
  if (message) messages.knobs.set(knob.field, message);
  else messages.knobs.delete(knob.field);
  input.classList.toggle('invalid', Boolean(message));
  input.setAttribute('aria-invalid', message ? 'true' : 'false');
}

// The world the form asks for. A knob whose text is not valid is marked
// and keeps its last applied value (`applied`), so the other knobs still
// work while it is being mended.
export function worldConfig(applied) {
  const cfg = {};
  let seed = applied.seed;
  for (const knob of WORLD) {
    const r = check(knob, knobInput(knob).value);
    markKnob(knob, r.error);
    const value = r.error ? applied[knob.field] : r.value;
    if (knob.field === 'seed') seed = value;
    else cfg[knob.field] = value;
  }
  return { cfg, seed };
}
