// The page's link: what runs now, in the URL hash, kept current, so a copy
// of the address bar opens the same scene (knobs.js checks and writes the
// values).

import { WORLD, formatHash } from './knobs.js';
import { $ } from './messages.js';

// `page`: { state, applied }; `linkPolicy()` names the left pane's policy
// when a link can; `trainValues()` gives the Train panel's settings (none
// while it is closed). Returns `updateLink()`.
export function makeLink(page, linkPolicy, trainValues = () => ({})) {
  const { state, applied } = page;
  // The applied world (not a knob's invalid text), the run knobs, and the
  // policies.
  const updateLink = () => {
    const values = Object.fromEntries(WORLD.map((k) => [k.key, applied[k.field]]));
    Object.assign(values, { speed: Number($('speed').value), sample: $('sample').checked ? 1 : 0,
      rays: $('rays').checked ? 1 : 0, k: Number($('k').value), policy: linkPolicy(),
      policy2: state.second ? $('policy2').value : undefined }, trainValues());
    const hash = formatHash(values);
    state.hash = hash;
    history.replaceState(null, '', hash);
    $('link').value = location.href;
  };
  // A hash typed into the address bar (not one this page wrote) is a new
  // link: open it.
  window.addEventListener('hashchange', () => { if (location.hash !== state.hash) location.reload(); });
  $('copy-link').addEventListener('click', async () => {
    updateLink();
    $('link').select();
    try {
      await navigator.clipboard.writeText(location.href);
      $('copy-link').textContent = 'Copied';
    } catch {
      // No clipboard (an insecure origin, or denied): the link is selected
      // in the field for a manual copy.
      $('copy-link').textContent = 'Select and copy';
    }
    setTimeout(() => { $('copy-link').textContent = 'Copy link'; }, 1500);
  });
  return updateLink;
}
