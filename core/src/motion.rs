//! Velocity and position update of one UAV for one step.

use crate::action::Action;
use crate::math::{Real, Vec3};
use crate::params::{DT, HORIZONTAL_DECAY, HORIZONTAL_GAIN, TOP_SPEED, VERTICAL_DECAY, VERTICAL_GAIN, VERTICAL_SNAP};
use crate::world::Uav;

#[inline]
fn horizontal(v: Real, input: i8) -> Real {
    if input == 0 { v * HORIZONTAL_DECAY } else { v + HORIZONTAL_GAIN * (TOP_SPEED * input as Real - v) }
}

#[inline]
fn vertical(v: Real, input: i8) -> Real {
    if input == 0 {
        let v = v * VERTICAL_DECAY;
        if v.abs() <= VERTICAL_SNAP { 0.0 } else { v }
    } else {
        v + VERTICAL_GAIN * (TOP_SPEED * input as Real - v)
    }
}

/// The velocity after one step of `action` from velocity `v` (m/s).
///
/// Each horizontal axis with input `s` moves 30 % of the way to `7 s` m/s
/// and decays by 0.96 without; the vertical axis uses 20 % and 0.94, and
/// snaps to rest below 0.01 m/s.
pub fn next_velocity(v: Vec3, action: Action) -> Vec3 {
    let [ix, iy, iz] = action.input();
    Vec3::new(horizontal(v.x, ix), vertical(v.y, iy), horizontal(v.z, iz))
}

/// Applies `action` to the UAV and moves it by `v dt`.
///
/// With the motor cut (see `EnvConfig::motor_cutoff`) inputs are ignored
/// and the UAV sinks as if it chose "down", until it chooses "up", which
/// restarts the motor.
pub fn advance(uav: &mut Uav, action: Action) {
    let effective = if uav.motor_off {
        if action == Action::Up {
            uav.motor_off = false;
            action
        } else {
            Action::Down
        }
    } else {
        action
    };
    uav.velocity = next_velocity(uav.velocity, effective);
    uav.position += uav.velocity * DT;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_step_from_rest() {
        // 0.3 * 7 = 2.1 m/s horizontally, 0.2 * 7 = 1.4 m/s vertically.
        let right = next_velocity(Vec3::ZERO, Action::Right);
        assert!((right.x - 2.1).abs() < 1e-6 && right.y == 0.0 && right.z == 0.0, "{right}");
        let back = next_velocity(Vec3::ZERO, Action::Backward);
        assert!((back.z + 2.1).abs() < 1e-6 && back.x == 0.0, "{back}");
        let up = next_velocity(Vec3::ZERO, Action::Up);
        assert!((up.y - 1.4).abs() < 1e-6);
    }

    #[test]
    fn top_speed_is_7_m_s_or_0_14_m_per_step() {
        let mut uav = Uav { position: Vec3::ZERO, velocity: Vec3::ZERO, holding: None, motor_off: false };
        for _ in 0..200 {
            advance(&mut uav, Action::Forward);
        }
        assert!((uav.velocity.z - 7.0).abs() < 1e-4, "{}", uav.velocity.z);
        let before = uav.position.z;
        advance(&mut uav, Action::Forward);
        assert!((uav.position.z - before - 0.14).abs() < 1e-5);
    }

    #[test]
    fn decay_factors_without_input() {
        let v = next_velocity(Vec3::new(1.0, 1.0, -2.0), Action::Hover);
        assert!((v.x - 0.96).abs() < 1e-7 && (v.z + 1.92).abs() < 1e-6);
        assert!((v.y - 0.94).abs() < 1e-7);
        // Only the commanded axis accelerates; the others decay.
        let v = next_velocity(Vec3::new(1.0, 1.0, 1.0), Action::Right);
        assert!((v.x - 2.8).abs() < 1e-6 && (v.z - 0.96).abs() < 1e-7 && (v.y - 0.94).abs() < 1e-7);
        // Small vertical speeds snap to zero.
        assert_eq!(next_velocity(Vec3::new(0.0, 0.0105, 0.0), Action::Hover).y, 0.0);
    }

    #[test]
    fn cut_motor_sinks_until_up() {
        let mut uav = Uav { position: Vec3::new(0.0, 3.0, 0.0), velocity: Vec3::ZERO, holding: None, motor_off: true };
        advance(&mut uav, Action::Right);
        assert!(uav.velocity.y < 0.0 && uav.velocity.x == 0.0 && uav.motor_off);
        advance(&mut uav, Action::Up);
        assert!(!uav.motor_off);
    }
}
