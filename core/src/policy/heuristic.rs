//! A scripted planner that reads only each UAV's own observation.
//!
//! It is the proof that the environment is solvable and the bar a learned
//! policy is compared with. Every UAV sees every other UAV's position and
//! cargo on its RADAR, so all of them compute the same task assignment
//! without talking: the free UAV nearest a waiting cargo fetches it, the
//! rest wait high and clear of the hubs.
//!
//! Flight is layered so paths cross only above hubs and pads: a big-cargo
//! pair flies stacked (bottom at 2.6 m, top at 4.6 m, so the hanging cube's
//! midpoint is over the pad when both are), small carriers at 3.6 m,
//! fetchers at 5.6 m, idle UAVs at 6.6 m; buildings end at 2 m. Each step a
//! UAV picks the action whose next velocity (the environment's own motion
//! model) comes closest to a desired velocity: toward its waypoint with a
//! braking profile, plus a push away from UAVs that come close.

use alloc::vec::Vec;

use super::{ActError, Policy, batch_size};
use crate::action::Action;
use crate::math::{Real, Vec2, Vec3, sqrt};
use crate::motion::next_velocity;
use crate::params::{BIG_CARGO, BIG_TETHER, SMALL_CARGO, TOP_SPEED, UAV_RADIUS};
use crate::sensors::{ObsLayout, ObsView, Scale};
use crate::world::CargoKind;

/// Cruise altitude of small carriers and of the bottom UAV of a pair.
const LOW_ALT: Real = 2.5;
/// Cruise altitude of the top UAV of a pair; a lone big holder waits here
/// over its cube.
const PAIR_TOP_ALT: Real = 4.5;
/// Cruise altitude of UAVs on their way to pick something up.
const FETCH_ALT: Real = 3.0;
/// Where the next in line waits beside a hub: high enough that carriers
/// pass below it.
const STAGE_ALT: Real = 3.5;
/// Altitude where idle UAVs wait.
const IDLE_ALT: Real = 5.5;
/// Below this a UAV may meet a building, so it moves sideways only near the
/// column of its target.
const SAFE_ALT: Real = 2.45;
/// Horizontal distance (m) under which a UAV counts as over its column and
/// may descend; buildings next to a pad start 0.5 m from its centre.
const COLUMN: Real = 0.06;
/// Within this of the column a low UAV holds its altitude while centring.
const CENTRING: Real = 0.3;
/// Another UAV this close (horizontally) to a target column occupies it.
const OCCUPIED: Real = 0.9;
/// A UAV waiting for a column to clear hovers this far from it.
const STAGE_OFFSET: Real = 1.2;
/// A building this close along an axis ray stands in the next cell (m).
const ADJACENT: Real = 0.6;
/// How far the centring target leans away from such a building (m).
const LEAN: Real = 0.03;
/// How far a UAV slips sideways out of a hub column at low altitude (m).
const LOW_EXIT: Real = 1.0;
/// Free ray length needed beyond the exit spot (m).
const BUILDING_CLEARANCE: Real = 0.6;
/// Horizontal offset (m) under which a UAV counts as centred ...
const SETTLED: Real = 0.03;
/// ... and the weight of horizontal velocity errors then.
const SETTLED_WEIGHT: Real = 0.2;
/// Altitude of the low route (m): the hanging cube touches pads from
/// here, and the rays see every rooftop above 1.005 m.
const LOW_ROUTE_ALT: Real = 1.2;
/// Above this a carrier takes the high road.
const LOW_ROUTE_MAX: Real = 1.6;
/// An axis offset under this (m) needs no leg: the pad is reached.
const LOW_ROUTE_DONE: Real = 0.3;
/// Weight of cross-track velocity errors on a rail.
const RAIL_WEIGHT: Real = 3.0;
/// ... and the speed along it (m/s) under which that axis is settled.
const LOW_ROUTE_SETTLED: Real = 2.0;
/// Idle UAVs keep at least this far (horizontally) from hub columns.
const HUB_CLEARANCE: Real = 2.0;
/// Height of the top UAV over the pad when a pair delivers.
const PAIR_TOP_DELIVERY_ALT: Real = 2.5;
/// Braking deceleration of the speed profile, horizontal and vertical (m/s^2).
const BRAKE_H: Real = 15.0;
const BRAKE_V: Real = 10.0;
/// Altitude errors below this (m) ask for no vertical speed.
const ALT_DEADBAND: Real = 0.12;
/// UAVs closer than this push each other away (m), at up to this speed (m/s).
const REPULSION_RANGE: Real = 1.5;
const REPULSION_SPEED: Real = 4.0;
/// The bottom UAV of a pair waits when the top is this far behind (m).
const PAIR_LAG: Real = 2.0;
/// UAVs within this height of each other dodge vertically (m).
const DODGE_BAND: Real = 0.4;
/// Softmax temperature turning action costs into probabilities.
const TEMPERATURE: Real = 0.5;

/// The scripted planner. Stateless: every decision comes from the current
/// observation, so one planner drives any number of UAVs.
#[derive(Clone, Debug)]
pub struct HeuristicPolicy {
    scale: Scale,
    view: ObsView,
    free: Vec<(Vec3, bool)>,
}

impl HeuristicPolicy {
    /// A planner for observations made with `scale` (see
    /// [`Scale::for_config`]).
    pub fn new(scale: Scale) -> Self {
        Self { scale, view: ObsView::default(), free: Vec::new() }
    }
}

/// What one UAV is doing this step.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Task {
    /// Fetch the cargo whose cube centre is here.
    Fetch { cube: Vec3, kind: CargoKind },
    /// Be next: wait beside the cube's column for the fetcher to finish.
    Stage { cube: Vec3 },
    /// Carry small cargo to this pad.
    CarrySmall { pad: Vec3 },
    /// Hold a big cargo alone and wait high over it for a partner.
    WaitForPartner { cube: Vec3 },
    /// Carry big cargo as the lower or upper UAV of the pair.
    CarryBig { pad: Vec3, top: bool, partner: Vec3 },
    /// Wait high and clear of the hubs.
    Idle,
}

fn xz(v: Vec3) -> Vec2 {
    Vec2::new(v.x, v.z)
}

fn horizontal_distance(a: Vec3, b: Vec3) -> Real {
    xz(a).distance(xz(b))
}

/// Where the waiting cube of a kind is: seen by the RADAR, or assumed on its
/// hub when the hub is beyond RADAR range; `None` when the hub is in range
/// and empty.
fn waiting_cube(v: &ObsView, kind: CargoKind) -> Option<Vec3> {
    let (seen, hub) = match kind {
        CargoKind::Small => (v.small_cargo, v.small_hub),
        CargoKind::Big => (v.big_cargo, v.big_hub),
    };
    let in_range = v.position.distance(hub) < crate::params::RADAR_CARGO_RANGE - 1.0;
    seen.or_else(|| (!in_range).then(|| hub + Vec3::new(0.0, kind.cube_side() * 0.5, 0.0)))
}

/// Whether a big holder at `p` is in the column over `cube`.
fn in_column(p: Vec3, cube: Vec3) -> bool {
    horizontal_distance(p, cube) < OCCUPIED
}

/// Whether the big holder at index `b` of `holders` holds its cube alone.
///
/// Pairs stay within the tether, so a holder with no other holder within it
/// is alone. When three are close (a pair leaving the hub as a new holder
/// takes the next cube), the lone one is the one waiting in the column over
/// the waiting cube, nearest to it.
fn is_lone(holders: &[Vec3], b: usize, cube: Option<Vec3>) -> bool {
    let close =
        |i: usize| holders.iter().enumerate().filter(|&(j, o)| j != i && o.distance(holders[i]) < BIG_TETHER).count();
    match close(b) {
        0 => true,
        1 => false,
        _ => cube.is_some_and(|c| {
            let mut nearest = None;
            for (i, p) in holders.iter().enumerate() {
                if close(i) >= 2 && in_column(*p, c) && nearest.is_none_or(|(_, d)| horizontal_distance(*p, c) < d) {
                    nearest = Some((i, horizontal_distance(*p, c)));
                }
            }
            nearest.is_some_and(|(i, _)| i == b)
        }),
    }
}

/// Positions of the big holders this UAV sees, itself first if it is one.
fn big_holders(v: &ObsView) -> Vec<Vec3> {
    let me = (v.holding == Some(CargoKind::Big)).then_some(v.position);
    me.into_iter()
        .chain(v.neighbours.iter().filter(|n| n.holding == Some(CargoKind::Big)).map(|n| n.position))
        .collect()
}

/// Whether some UAV holds the waiting big cube alone, near it.
fn has_lone_holder(v: &ObsView, cube: Vec3) -> bool {
    let holders = big_holders(v);
    (0..holders.len()).any(|b| holders[b].distance(cube) < BIG_TETHER && is_lone(&holders, b, Some(cube)))
}

/// Assigns jobs to the free UAVs, identically for every UAV that sees the
/// same positions: first the fetch of each waiting cube, then the "next in
/// line" places beside each hub (one for small cargo, and one for big cargo
/// while it has no holder, who will be the partner), nearest pair first.
/// Returns this UAV's job, if it has one.
fn assign(v: &ObsView, free: &mut Vec<(Vec3, bool)>) -> Option<Task> {
    free.clear();
    free.push((v.position, true));
    free.extend(v.neighbours.iter().filter(|n| n.holding.is_none()).map(|n| (n.position, false)));
    let small = waiting_cube(v, CargoKind::Small);
    let big = waiting_cube(v, CargoKind::Big);
    // Small cargo first: one UAV carries it, so it earns a point in about
    // half the UAV time a big cargo needs per point.
    let rounds = [
        [small.map(|cube| Task::Fetch { cube, kind: CargoKind::Small }), None],
        [big.map(|cube| Task::Fetch { cube, kind: CargoKind::Big }), None],
        [small.map(|cube| Task::Stage { cube }), None],
        [big.filter(|&c| !has_lone_holder(v, c)).map(|cube| Task::Stage { cube }), None],
    ];
    for mut slots in rounds {
        loop {
            let mut best: Option<(Real, Real, Real, usize, usize)> = None;
            for (t, slot) in slots.iter().enumerate() {
                let Some(Task::Fetch { cube, .. } | Task::Stage { cube }) = slot else { continue };
                for (u, (p, _)) in free.iter().enumerate() {
                    // Ties broken by position so every UAV agrees.
                    // Horizontal distance counts most, so the UAV waiting
                    // over a column is the one that goes down it.
                    let d = horizontal_distance(*p, *cube) + 0.5 * (p.y - cube.y).abs();
                    let key = (d, p.x, p.z, u, t);
                    if best.is_none_or(|b| (key.0, key.1, key.2) < (b.0, b.1, b.2)) {
                        best = Some(key);
                    }
                }
            }
            let Some((_, _, _, u, t)) = best else { break };
            if free[u].1 {
                return slots[t];
            }
            free.swap_remove(u);
            slots[t] = None;
        }
    }
    None
}

/// The task of a UAV holding big cargo: alone (wait) or paired (carry).
fn big_task(v: &ObsView) -> Task {
    let holders = big_holders(v);
    let cube = v.big_cargo;
    if is_lone(&holders, 0, cube) {
        return Task::WaitForPartner { cube: cube.unwrap_or(v.big_hub + Vec3::new(0.0, BIG_CARGO * 0.5, 0.0)) };
    }
    // The partner: the nearest other close holder that is not alone.
    let partner = (1..holders.len())
        .filter(|&i| holders[i].distance(v.position) < BIG_TETHER && !is_lone(&holders, i, cube))
        .map(|i| holders[i])
        .min_by(|a, b| a.distance(v.position).total_cmp(&b.distance(v.position)))
        .unwrap_or(holders[1.min(holders.len() - 1)]);
    let pad = v.destination.unwrap_or(v.position);
    let top = (v.position.y, v.position.x, v.position.z) > (partner.y, partner.x, partner.z);
    Task::CarryBig { pad, top, partner }
}

fn task(v: &ObsView, free: &mut Vec<(Vec3, bool)>) -> Task {
    match v.holding {
        Some(CargoKind::Small) => Task::CarrySmall { pad: v.destination.unwrap_or(v.position) },
        Some(CargoKind::Big) => big_task(v),
        None => assign(v, free).unwrap_or(Task::Idle),
    }
}

/// Desired speed along one axis to close `error` metres and stop there.
fn profile(error: Real, brake: Real) -> Real {
    let s = sqrt(2.0 * brake * error.abs()).min(TOP_SPEED);
    if error < 0.0 { -s } else { s }
}

/// A waypoint: fly to the column over `target` at altitude `cruise`, then
/// descend or climb to `target.y` over it.
struct Leg {
    target: Vec3,
    cruise: Real,
    /// The pair partner, who shares the column on purpose.
    partner: Option<Vec3>,
    /// Moving along one axis through low cells: keep the cross-track
    /// coordinate tight, since the walls of the next row are 8 cm away.
    rail: bool,
}

impl Leg {
    /// Desired velocity from the UAV's position, given the other UAVs, and
    /// how much x and z velocity errors matter against vertical ones.
    fn velocity(&self, v: &ObsView) -> (Vec3, Vec2) {
        let me = v.position;
        let mut column = xz(self.target);
        // Near the column, lean away from buildings right beside it: the
        // last centimetres of centring are noisy, and a wall is 8 cm away.
        if xz(me).distance(column) < CENTRING {
            for (r, d) in AXIS_RAYS {
                if v.rays[r].building && v.rays[r].distance < ADJACENT {
                    column -= d * LEAN;
                }
            }
        }
        let mut off = column - xz(me);
        let others = v.neighbours.iter().filter(|n| Some(n.position) != self.partner);
        // A column holding a UAV near our altitude is busy: wait beside it.
        // One well above or below leaves room to come in over or under it.
        let busy = off.length() > OCCUPIED
            && others.clone().any(|n| xz(n.position).distance(column) < OCCUPIED && (n.position.y - me.y).abs() < 1.0);
        let mut goal_y = self.cruise;
        if busy {
            column = beside(v, column);
            off = column - xz(me);
        } else if off.length() <= COLUMN {
            goal_y = self.target.y;
        } else if off.length() <= CENTRING {
            // Nearly over it: come down to just above the rooftops while
            // centring, but no lower until centred.
            let roof = (SAFE_ALT + 0.1).max(self.target.y);
            goal_y = if me.y > roof { roof } else { me.y.max(self.target.y) };
        }
        // Keep well above any UAV below in the same column, even as it climbs.
        for n in others.filter(|n| n.position.y < me.y && xz(n.position).distance(column) < OCCUPIED) {
            goal_y = goal_y.max(n.position.y + 1.2);
        }
        // Low and away from the target column, stay centred in the current
        // cell (cell centres are whole metres) while climbing.
        let low = me.y < SAFE_ALT.min(self.cruise) - 0.1;
        if low && off.length() > CENTRING {
            off = Vec2::new(libm::roundf(me.x), libm::roundf(me.z)) - xz(me);
        }
        let d = off.length();
        let horizontal = if d > 0.0 { off / d * profile(d, BRAKE_H) } else { Vec2::ZERO };
        // Cruise altitude only needs to be roughly right: a dead band stops
        // the up-down chatter that would steal every other step from travel.
        let dy = goal_y - me.y;
        let cruising = goal_y == self.cruise && goal_y != self.target.y;
        let vertical = if cruising && dy.abs() < ALT_DEADBAND { 0.0 } else { profile(dy, BRAKE_V) };
        // Centred within tolerance, vertical progress matters more than the
        // last horizontal centimetres.
        let settled = if d < SETTLED { SETTLED_WEIGHT } else { 1.0 };
        let mut weight = Vec2::splat(settled);
        if self.rail {
            if off.x.abs() < off.y.abs() {
                weight.x = RAIL_WEIGHT;
            } else {
                weight.y = RAIL_WEIGHT;
            }
        }
        (Vec3::new(horizontal.x, vertical, horizontal.y), weight)
    }
}

/// Where to wait beside `column`: [`STAGE_OFFSET`] from it on our side, or
/// turned by quarter turns until the spot is clear of both hub columns, so
/// a waiting UAV never blocks a hub.
fn beside(v: &ObsView, column: Vec2) -> Vec2 {
    let out = xz(v.position) - column;
    let dir = if out.length() > 1e-3 { out / out.length() } else { Vec2::X };
    let hubs = [xz(v.small_hub), xz(v.big_hub)];
    let clear = |p: Vec2| hubs.iter().all(|h| h.distance(column) < 1e-3 || h.distance(p) >= OCCUPIED + UAV_RADIUS);
    [dir, dir.perp(), -dir, -dir.perp()]
        .into_iter()
        .map(|d| column + d * STAGE_OFFSET)
        .find(|&p| clear(p))
        .unwrap_or(column + dir * STAGE_OFFSET)
}

/// Ray indices of the four axis directions (+z, +x, -x, -z) and their
/// unit vectors in the (x, z) plane.
const AXIS_RAYS: [(usize, Vec2); 4] =
    [(0, Vec2::new(0.0, 1.0)), (3, Vec2::new(1.0, 0.0)), (4, Vec2::new(-1.0, 0.0)), (7, Vec2::new(0.0, -1.0))];

/// A way out of a hub column at low altitude, so the next UAV can come down
/// while this one climbs next door: the spot [`LOW_EXIT`] along an axis whose
/// ray sees no building in the neighbouring cell, preferring the side
/// toward `toward`. `None` once out of the column, or when no side is free.
///
/// Moving along an axis, centred in its row, the UAV sweeps only that row,
/// which is exactly what the ray of that axis sees.
fn low_exit(v: &ObsView, column: Vec3, toward: Vec3) -> Option<Vec3> {
    let me = v.position;
    if me.y >= SAFE_ALT || horizontal_distance(me, column) > OCCUPIED {
        return None;
    }
    let want = xz(toward) - xz(column);
    let moved = xz(me) - xz(column);
    let hubs = [xz(v.small_hub), xz(v.big_hub)];
    AXIS_RAYS
        .iter()
        .filter(|(r, d)| {
            // Rays start where we are, so count the way already covered.
            let ray = v.rays[*r];
            !ray.building || ray.distance > LOW_EXIT + BUILDING_CLEARANCE - moved.dot(*d)
        })
        .map(|(_, d)| *d)
        .filter(|d| hubs.iter().all(|h| h.distance(xz(column) + *d * LOW_EXIT) > 0.5))
        // Keep going the way we already slipped; else away from a building
        // next door (sliding along its wall invites a scrape); else toward
        // where we head.
        .max_by(|a, b| exit_score(v, *a, moved, want).total_cmp(&exit_score(v, *b, moved, want)))
        .map(|d| {
            let p = xz(column) + d * LOW_EXIT;
            Vec3::new(p.x, me.y.max(crate::params::CARRY_MIN_HEIGHT + 0.1), p.y)
        })
}

fn exit_score(v: &ObsView, d: Vec2, moved: Vec2, want: Vec2) -> Real {
    let beside = AXIS_RAYS
        .iter()
        .filter(|(r, _)| v.rays[*r].building && v.rays[*r].distance < ADJACENT)
        .map(|(_, n)| -n.dot(d))
        .sum::<Real>();
    10.0 * moved.dot(d) + 2.0 * beside + d.dot(want) / want.length().max(1e-3)
}

/// The next waypoint of a low, rook-like route to `pad` for a UAV that is
/// already low: along one axis, centred in its row of cells, when that
/// axis's ray sees no building before the turn. A small cargo hanging 1.2 m
/// below touches its pad from [`LOW_ROUTE_ALT`], so the carrier delivers in
/// passing, with no climb and no descent. `None` when high, or when every
/// axis still needed is blocked (then it climbs over).
fn low_route(v: &ObsView, pad: Vec3) -> Option<Vec3> {
    let me = v.position;
    if me.y > LOW_ROUTE_MAX {
        return None;
    }
    let to = xz(pad) - xz(me);
    let cell = Vec2::new(libm::roundf(me.x), libm::roundf(me.z));
    let hubs = [xz(v.small_hub), xz(v.big_hub)];
    // Each axis still to cover, the ray that looks along it, and the
    // waypoint at its end (keeping the other coordinate on the row centre).
    let legs = [
        (to.x, if to.x > 0.0 { 3 } else { 4 }, Vec2::new(pad.x, cell.y)),
        (to.y, if to.y > 0.0 { 0 } else { 7 }, Vec2::new(cell.x, pad.z)),
    ];
    // An axis is done when close and nearly stopped along it, so momentum
    // does not carry the UAV past the turn into the next row's walls.
    let needed = |delta: Real, ray: usize| {
        let speed = if ray == 3 || ray == 4 { v.velocity.x } else { v.velocity.z };
        delta.abs() > LOW_ROUTE_DONE || speed.abs() > LOW_ROUTE_SETTLED
    };
    let open = |&(delta, ray, end): &(Real, usize, Vec2)| {
        let r = v.rays[ray];
        let clear = !r.building || r.distance > delta.abs() + 0.5;
        // Never slip through a hub column, where others come down.
        let start = xz(me);
        let through_hub = hubs.iter().any(|h| {
            let t = (*h - start).dot(end - start) / (end - start).length_squared().max(1e-6);
            (0.0..=1.0).contains(&t)
                && (start + (end - start) * t).distance(*h) < OCCUPIED
                && h.distance(start) > OCCUPIED
        });
        needed(delta, ray) && clear && !through_hub
    };
    let mut options: Vec<_> = legs.iter().filter(|l| open(l)).collect();
    if legs.iter().all(|l| !needed(l.0, l.1)) {
        return Some(Vec3::new(pad.x, LOW_ROUTE_ALT, pad.z));
    }
    // Longer axis first, and keep to the axis we are already moving along.
    let speed = |l: &&(Real, usize, Vec2)| if l.1 == 3 || l.1 == 4 { v.velocity.x.abs() } else { v.velocity.z.abs() };
    options.sort_by(|a, b| (speed(b) + b.0.abs()).total_cmp(&(speed(a) + a.0.abs())));
    options.first().map(|l| Vec3::new(l.2.x, LOW_ROUTE_ALT, l.2.y))
}

/// The leg a task flies.
fn leg(v: &ObsView, task: Task) -> Leg {
    let plain = |target: Vec3, cruise: Real| Leg { target, cruise, partner: None, rail: false };
    let rail = |target: Vec3| Leg { target, cruise: target.y, partner: None, rail: true };
    match task {
        Task::Fetch { cube, kind } => {
            // Aim a little into the cube so the touch happens on the way.
            let top = cube.y + kind.cube_side() * 0.5;
            let depth = if kind == CargoKind::Small { SMALL_CARGO * 0.5 } else { 0.1 };
            plain(Vec3::new(cube.x, top + UAV_RADIUS - depth, cube.z), FETCH_ALT)
        }
        // Next in line waits over the column, above the UAV working in it,
        // and comes down as soon as that one has left sideways.
        Task::Stage { cube } => plain(Vec3::new(cube.x, STAGE_ALT, cube.z), STAGE_ALT),
        Task::CarrySmall { pad } => match low_exit(v, v.small_hub, pad).or_else(|| low_route(v, pad)) {
            Some(spot) => rail(spot),
            None => plain(Vec3::new(pad.x, 1.1, pad.z), LOW_ALT),
        },
        // A lone holder climbs out of the column and waits beside it, leaving
        // the column to the partner waiting above.
        Task::WaitForPartner { cube } => match low_exit(v, cube, v.small_hub) {
            Some(spot) => rail(spot),
            None => {
                let spot = beside(v, xz(cube));
                plain(Vec3::new(spot.x, LOW_ALT, spot.y), LOW_ALT)
            }
        },
        Task::CarryBig { pad, top: false, partner } => {
            Leg { target: Vec3::new(pad.x, 1.0, pad.z), cruise: LOW_ALT, partner: Some(partner), rail: false }
        }
        Task::CarryBig { pad, top: true, partner } => {
            // The top UAV keeps over its partner, and comes down with it at
            // the pad so the cube's midpoint reaches the pad.
            let at_pad = horizontal_distance(partner, pad) < CENTRING;
            let y = if at_pad { PAIR_TOP_DELIVERY_ALT.max(partner.y + 1.4) } else { PAIR_TOP_ALT };
            Leg { target: Vec3::new(partner.x, y, partner.z), cruise: y, partner: Some(partner), rail: false }
        }
        Task::Idle => {
            let mut spot = xz(v.position);
            for hub in [xz(v.small_hub), xz(v.big_hub)] {
                let away = spot - hub;
                if away.length() < HUB_CLEARANCE {
                    let dir = if away.length() > 1e-3 { away / away.length() } else { Vec2::X };
                    spot = hub + dir * HUB_CLEARANCE;
                }
            }
            plain(Vec3::new(spot.x, IDLE_ALT, spot.y), IDLE_ALT)
        }
    }
}

/// A push away from every UAV within [`REPULSION_RANGE`], except the pair
/// partner.
fn repulsion(v: &ObsView, task: Task) -> Vec3 {
    let partner = match task {
        Task::CarryBig { partner, .. } => Some(partner),
        _ => None,
    };
    let mut push = Vec3::ZERO;
    for n in v.neighbours.iter().filter(|n| n.distance < REPULSION_RANGE && Some(n.position) != partner) {
        let away = v.position - n.position;
        let mut dir = if n.distance > 1e-4 { away / n.distance } else { Vec3::X };
        // Two UAVs on one level would only push sideways, often head-on:
        // the one further along x (then z) also climbs out of the way.
        if away.y.abs() < DODGE_BAND && (v.position.x, v.position.z) > (n.position.x, n.position.z) {
            dir.y += 1.0;
        }
        push += dir * REPULSION_SPEED * (REPULSION_RANGE - n.distance) / REPULSION_RANGE;
    }
    push
}

impl Policy for HeuristicPolicy {
    fn probabilities(&mut self, obs: &[Real], layout: &ObsLayout, out: &mut [Real]) -> Result<(), ActError> {
        batch_size(obs, layout, out)?;
        let len = layout.len();
        for (row, probs) in obs.chunks_exact(len).zip(out.chunks_exact_mut(Action::COUNT)) {
            // Rows have the layout's length: `batch_size` checked it.
            if self.view.read(row, layout, &self.scale).is_err() {
                return Err(ActError::Batch { buffer: "observations", got: obs.len(), expected: len });
            }
            let t = task(&self.view, &mut self.free);
            let (mut want, weight) = leg(&self.view, t).velocity(&self.view);
            want += repulsion(&self.view, t);
            // The bottom UAV of a pair waits when its partner lags behind;
            // the top one climbs over its partner before closing in.
            let hold = match t {
                Task::CarryBig { top: false, partner, .. } => {
                    horizontal_distance(partner, self.view.position) > PAIR_LAG
                }
                Task::CarryBig { top: true, partner, .. } => self.view.position.y < partner.y + 0.9,
                _ => false,
            };
            if hold {
                want.x = 0.0;
                want.z = 0.0;
            }
            let mut best = Real::INFINITY;
            for (p, a) in probs.iter_mut().zip(Action::ALL) {
                let e = next_velocity(self.view.velocity, a) - want;
                let cost = weight.x * e.x * e.x + weight.y * e.z * e.z + e.y * e.y;
                *p = cost;
                best = best.min(cost);
            }
            let mut sum = 0.0;
            for p in probs.iter_mut() {
                *p = libm::expf(-(*p - best) / TEMPERATURE);
                sum += *p;
            }
            for p in probs.iter_mut() {
                *p /= sum;
            }
        }
        Ok(())
    }
}
