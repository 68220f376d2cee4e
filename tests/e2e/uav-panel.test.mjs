// The selected UAV's event log in words (www/uav-panel.js), without a
// browser: every event kind the core reports, in its serde form.

import { test } from 'node:test';
import assert from 'node:assert/strict';
import { describe } from '../../www/uav-panel.js';

test('every event kind is told in words', () => {
  const cases = [
    [{ type: 'collision', uav: 2, with: { uav: 4 } }, 'hit UAV 4'],
    [{ type: 'collision', uav: 2, with: { building: 1 } }, 'hit a building'],
    [{ type: 'small_picked_up', uav: 2, cargo: 7 }, 'picked up small cargo'],
    [{ type: 'big_first_holder', uav: 2, cargo: 7 }, 'holds big cargo, waits for a partner'],
    [{ type: 'big_paired', first: 2, second: 0, cargo: 7 }, 'carries big cargo with UAV 0'],
    [{ type: 'big_paired', first: 3, second: 2, cargo: 7 }, 'carries big cargo with UAV 3'],
    [{ type: 'small_delivered', uav: 2, cargo: 7 }, 'delivered small cargo'],
    [{ type: 'big_delivered', first: 2, second: 0, cargo: 7 }, 'delivered big cargo'],
    [{ type: 'lone_drop', uav: 2, cargo: 7 }, 'strayed from its big cargo and dropped it'],
    [{ type: 'pair_drop', first: 2, second: 0, cargo: 7 }, 'the pair separated and dropped its big cargo'],
  ];
  for (const [event, words] of cases) assert.equal(describe(event, 2), words);
});
