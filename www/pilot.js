// Selecting a UAV, and flying it yourself: the selection watches its
// events, and the controls go with the selection. The last key still held
// decides; keys pressed in a knob's field do not fly.

import * as THREE from 'three';
import { $ } from './messages.js';
import { KEYS } from './uav-panel.js';

// Installs the pilot's controls on `pg`, picking in `view`; returns
// `select(i)` (-1: none), as a click on UAV i does.
export function installPilot(pg, state, view) {
  const select = (i) => {
    state.selected = i;
    pg.watch(i);
    $('pilot').disabled = i < 0;
    if ($('pilot').checked) {
      if (i < 0) {
        $('pilot').checked = false;
        pg.release_controls();
      } else {
        pg.take_controls(i);
      }
    }
  };
  $('pilot').addEventListener('change', () => {
    if ($('pilot').checked && state.selected >= 0) pg.take_controls(state.selected);
    else pg.release_controls();
    $('pilot').blur();
  });
  const held = [];
  const flying = (e) => pg.pilot() >= 0 && !(e.target instanceof HTMLInputElement || e.target instanceof HTMLSelectElement);
  const steer = () => { if (pg.pilot() >= 0) pg.set_pilot_action(held.length ? KEYS[held[held.length - 1]] : 0); };
  window.addEventListener('keydown', (e) => {
    const key = e.key.toLowerCase();
    if (!(key in KEYS) || !flying(e)) return;
    e.preventDefault();
    if (!held.includes(key)) held.push(key);
    steer();
  });
  window.addEventListener('keyup', (e) => {
    const key = e.key.toLowerCase();
    const at = held.indexOf(key);
    if (at >= 0) held.splice(at, 1);
    steer();
  });
  window.addEventListener('blur', () => { held.length = 0; steer(); });
  if (view) {
    const ray = new THREE.Raycaster();
    view.renderer.domElement.addEventListener('click', (e) => {
      const r = view.renderer.domElement.getBoundingClientRect();
      const ndc = new THREE.Vector2(((e.clientX - r.left) / r.width) * 2 - 1, -((e.clientY - r.top) / r.height) * 2 + 1);
      ray.setFromCamera(ndc, view.camera);
      const hit = ray.intersectObject(view.meshes.uavs)[0];
      select(hit ? hit.instanceId : -1);
      if (!hit) $('selected').textContent = 'Click a UAV to see its action probabilities and what it senses.';
    });
  }
  return select;
}
