//! Where each sensor sits in the observation vector.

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
}
