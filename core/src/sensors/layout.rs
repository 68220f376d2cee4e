//! Where each sensor sits in the observation vector.

use alloc::format;
use alloc::string::String;
use alloc::vec::Vec;
use core::ops::Range;

/// Floats of the ray-cast sensor: 9 rays x [building, nothing, fraction].
pub const RAYCAST_LEN: usize = 27;
/// Floats of the INS: position, velocity, held-cargo one-hot.
pub const INS_LEN: usize = 9;
/// Floats per RADAR slot of another UAV: position, distance, cargo one-hot.
pub const RADAR_SLOT_LEN: usize = 7;
/// Floats of the RADAR after the UAV slots: hubs (8), nearest waiting cargo
/// (8), destination (4).
pub const RADAR_FIXED_LEN: usize = 20;

/// A contiguous slice of the observation vector.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Span {
    /// First index.
    pub start: usize,
    /// Number of floats.
    pub len: usize,
}

impl Span {
    /// The indices it covers.
    pub fn range(self) -> Range<usize> {
        self.start..self.start + self.len
    }
}

/// The observation layout: total size and the named sensor slices that the
/// fusion actor reads.
///
/// # Example
/// ```
/// use fmaac_core::ObsLayout;
/// let layout = ObsLayout::new(4); // 5 UAVs: 4 RADAR slots
/// assert_eq!(layout.len(), 84);
/// assert_eq!(layout.radar.range(), 36..84);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct ObsLayout {
    /// Ray-cast slice.
    pub raycast: Span,
    /// INS slice.
    pub ins: Span,
    /// RADAR slice.
    pub radar: Span,
    /// RADAR slots for other UAVs.
    pub radar_slots: usize,
}

impl ObsLayout {
    /// The layout with `radar_slots` slots for other UAVs.
    pub fn new(radar_slots: usize) -> Self {
        let raycast = Span { start: 0, len: RAYCAST_LEN };
        let ins = Span { start: RAYCAST_LEN, len: INS_LEN };
        let radar = Span { start: RAYCAST_LEN + INS_LEN, len: RADAR_SLOT_LEN * radar_slots + RADAR_FIXED_LEN };
        Self { raycast, ins, radar, radar_slots }
    }

    /// Floats per observation.
    pub fn len(&self) -> usize {
        self.radar.start + self.radar.len
    }

    /// Always false: every layout has the ray-cast and INS slices.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The sensors by name, in vector order.
    pub fn sensors(&self) -> [(&'static str, Span); 3] {
        [("raycast", self.raycast), ("ins", self.ins), ("radar", self.radar)]
    }

    /// A short name for every float, in vector order ("ray 90 deg
    /// distance", "vx", "UAV 2 distance", "big hub x", ...): for tables and
    /// the playground's sensor view.
    pub fn names(&self) -> Vec<String> {
        let mut v = Vec::with_capacity(self.len());
        for a in crate::params::RAY_ANGLES_DEG {
            for what in ["building", "clear", "distance"] {
                v.push(format!("ray {a} deg {what}"));
            }
        }
        v.extend(["x", "y", "z", "vx", "vy", "vz", "holds none", "holds small", "holds big"].map(String::from));
        for k in 1..=self.radar_slots {
            for what in ["x", "y", "z", "distance", "holds none", "holds small", "holds big"] {
                v.push(format!("UAV {k} {what}"));
            }
        }
        for pair in [["big hub", "small hub"], ["big cargo", "small cargo"]] {
            for thing in pair {
                v.extend(["x", "y", "z"].map(|c| format!("{thing} {c}")));
            }
            v.extend(pair.map(|thing| format!("{thing} distance")));
        }
        v.extend(["destination x", "destination y", "destination z", "destination distance"].map(String::from));
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_float_has_a_name_in_vector_order() {
        for slots in [0, 4, 11] {
            let l = ObsLayout::new(slots);
            let names = l.names();
            assert_eq!(names.len(), l.len(), "{slots} slots");
            assert_eq!(names[0], "ray 90 deg building");
            assert_eq!(names[26], "ray 270 deg distance");
            assert_eq!(names[l.ins.start + 3], "vx");
            assert_eq!(names[l.radar.start + RADAR_SLOT_LEN * slots], "big hub x");
            assert_eq!(names[l.radar.start + RADAR_SLOT_LEN * slots + 7], "small hub distance");
            assert_eq!(names[l.radar.start + RADAR_SLOT_LEN * slots + 15], "small cargo distance");
            assert_eq!(names[l.len() - 1], "destination distance");
        }
        let names = ObsLayout::new(4).names();
        assert_eq!(
            (names[36].as_str(), names[42].as_str(), names[57].as_str()),
            ("UAV 1 x", "UAV 1 holds big", "UAV 4 x")
        );
    }
}
