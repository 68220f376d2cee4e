//! The seven discrete actions of a UAV.

/// One UAV's action for one step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, serde::Serialize, serde::Deserialize)]
#[repr(u8)]
pub enum Action {
    /// No input: every axis decays.
    #[default]
    Hover = 0,
    /// Accelerate toward +z.
    Forward = 1,
    /// Accelerate toward -z.
    Backward = 2,
    /// Accelerate toward +x.
    Right = 3,
    /// Accelerate toward -x.
    Left = 4,
    /// Accelerate upward (+y).
    Up = 5,
    /// Accelerate downward (-y).
    Down = 6,
}

impl Action {
    /// Number of actions.
    pub const COUNT: usize = 7;
    /// All actions, by index.
    pub const ALL: [Action; 7] =
        [Action::Hover, Action::Forward, Action::Backward, Action::Right, Action::Left, Action::Up, Action::Down];

    /// The action with this index, if it is one (0..7).
    pub fn from_index(index: usize) -> Option<Self> {
        Self::ALL.get(index).copied()
    }

    /// The action's name in lower case (`hover`, `forward`, ...), as the
    /// command line spells it.
    pub fn name(self) -> &'static str {
        ["hover", "forward", "backward", "right", "left", "up", "down"][self as usize]
    }

    /// The action named `name` (any case), if it is one.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|a| a.name().eq_ignore_ascii_case(name))
    }

    /// Commanded direction per axis: (x, y, z), each in {-1, 0, +1}.
    pub fn input(self) -> [i8; 3] {
        match self {
            Action::Hover => [0, 0, 0],
            Action::Forward => [0, 0, 1],
            Action::Backward => [0, 0, -1],
            Action::Right => [1, 0, 0],
            Action::Left => [-1, 0, 0],
            Action::Up => [0, 1, 0],
            Action::Down => [0, -1, 0],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indices_round_trip() {
        for (i, a) in Action::ALL.iter().enumerate() {
            assert_eq!(Action::from_index(i), Some(*a));
            assert_eq!(*a as usize, i);
        }
        assert_eq!(Action::from_index(7), None);
        for a in Action::ALL {
            assert_eq!(Action::from_name(a.name()), Some(a));
            assert_eq!(Action::from_name(&a.name().to_uppercase()), Some(a));
        }
        assert_eq!(Action::from_name("sideways"), None);
    }
}
