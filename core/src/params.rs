//! The fixed numbers of the scene, each written once.
//!
//! Sizes and rewards come from the original Unity project and the paper's
//! Table 3; all lengths are metres, times are seconds or steps.

use crate::math::Real;

/// Simulated time of one step (s).
pub const DT: Real = 0.02;
/// Top speed on every axis (m/s).
pub const TOP_SPEED: Real = 7.0;
/// Horizontal velocity gain toward the commanded speed, per step.
pub const HORIZONTAL_GAIN: Real = 0.3;
/// Horizontal velocity decay without input, per step.
pub const HORIZONTAL_DECAY: Real = 0.96;
/// Vertical velocity gain toward the commanded speed, per step.
pub const VERTICAL_GAIN: Real = 0.2;
/// Vertical velocity decay without input, per step.
pub const VERTICAL_DECAY: Real = 0.94;
/// Vertical speeds at or below this snap to zero without input (m/s).
pub const VERTICAL_SNAP: Real = 0.01;
/// Collision sphere of a UAV (the drone mesh is about 0.84 m across).
pub const UAV_RADIUS: Real = 0.42;
/// A UAV carrying cargo is held at least this high.
pub const CARRY_MIN_HEIGHT: Real = 1.0;
/// Impact speed above which the optional motor cut-off trips (m/s).
pub const MOTOR_CUTOFF_SPEED: Real = 10.0;
/// Gap under which two bodies count as touching (for contacts and pick-ups).
pub const CONTACT_SKIN: Real = 0.02;

/// Spawn box of the UAVs: x and z in `[-SPAWN_HALF_WIDTH, SPAWN_HALF_WIDTH]`.
pub const SPAWN_HALF_WIDTH: Real = 2.0;
/// Spawn box of the UAVs: y in `[SPAWN_MIN_Y, SPAWN_MAX_Y]`.
pub const SPAWN_MIN_Y: Real = 3.0;
/// Top of the spawn box.
pub const SPAWN_MAX_Y: Real = 6.0;
/// Random draws per UAV before the spawn falls back to a free lattice point.
pub const SPAWN_TRIES: usize = 100;

/// Building footprint half width (buildings are 1 x 2 x 1 boxes).
pub const BUILDING_HALF_WIDTH: Real = 0.5;
/// Building half height.
pub const BUILDING_HALF_HEIGHT: Real = 1.0;

/// Side of the small-cargo hub pad and of small destination pads.
pub const SMALL_PAD: Real = 0.7;
/// Side of the big-cargo hub pad and of big destination pads.
pub const BIG_PAD: Real = 1.4;
/// Thickness of a pad's trigger volume above the floor.
pub const PAD_TRIGGER_HEIGHT: Real = 0.1;
/// Side of a small cargo cube.
pub const SMALL_CARGO: Real = 0.5;
/// Side of a big cargo cube.
pub const BIG_CARGO: Real = 1.0;
/// Held cargo hangs this far below the UAV (or the pair's midpoint).
pub const HANG_DEPTH: Real = 1.2;
/// Lowest centre height of a hanging cube.
pub const HANG_MIN_Y: Real = 0.3;
/// A lone big-cargo holder farther than this from the cube drops it, and a
/// pair farther apart than this drops its cube.
pub const BIG_TETHER: Real = 5.0;

/// Ray-cast sensor: directions in degrees, in the original's order; the
/// last two coincide, as in the original layout.
pub const RAY_ANGLES_DEG: [Real; 9] = [90.0, 45.0, 135.0, 0.0, 180.0, -45.0, 225.0, -90.0, 270.0];
/// Ray-cast sensor: sphere-cast radius.
pub const RAY_RADIUS: Real = 0.195;
/// Ray-cast sensor: length.
pub const RAY_LENGTH: Real = 3.25;
/// RADAR sees waiting cargo up to this distance.
pub const RADAR_CARGO_RANGE: Real = 15.0;

/// Reward: a UAV picks up a small cargo.
pub const R_SMALL_PICKUP: Real = 20.0;
/// Reward: small cargo delivered.
pub const R_SMALL_DELIVERY: Real = 20.0;
/// Reward: the first UAV takes hold of a big cargo.
pub const R_BIG_FIRST: Real = 10.0;
/// Reward to the second UAV that joins a big cargo.
pub const R_BIG_SECOND: Real = 20.0;
/// Reward to the first holder when the second joins.
pub const R_BIG_PARTNER_JOINED: Real = 10.0;
/// Reward to each holder: big cargo delivered.
pub const R_BIG_DELIVERY: Real = 30.0;
/// Penalty: a lone big-cargo holder strays and drops it.
pub const R_BIG_LONE_DROP: Real = -8.0;
/// Penalty to each holder: a pair separates and drops its big cargo.
pub const R_BIG_PAIR_DROP: Real = -15.0;
/// Penalty when a contact with a building or another UAV begins.
pub const R_COLLISION: Real = -10.0;
/// Driving reward per metre of approach to the current target.
pub const DRIVING_GAIN: Real = 0.5;
/// Score weight of a big delivery (Score = small + 1.5 big).
pub const BIG_SCORE_WEIGHT: Real = 1.5;
