//! The discrete actions (§8.3.1): five selections and six manipulations.

/// A picking location the agent can select.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Location {
    /// The home location at O: absorbing, manipulations do nothing.
    Home,
    /// The target's centre.
    Target,
    /// A tool picking location, `0..3` for M1..M3.
    Tool(u8),
}

impl Location {
    /// Index into the one-hot part of the distance sensor: home, target, M1, M2, M3.
    #[must_use]
    pub const fn one_hot_index(self) -> usize {
        match self {
            Location::Home => 0,
            Location::Target => 1,
            Location::Tool(i) => 2 + i as usize,
        }
    }
}

/// One action.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Action {
    /// Select a picking location (allowed only inside the interaction range).
    Select(Location),
    /// Rotate the selected object by −π/4 (`false`) or +π/4 (`true`) about the selected location.
    Rotate {
        /// Counter-clockwise when `true`.
        positive: bool,
    },
    /// Move the selected object one unit along an axis of the active frame.
    Move {
        /// 0 for axis1, 1 for axis2.
        axis: u8,
        /// Along the axis when `true`, against it when `false`.
        positive: bool,
    },
}

/// The six manipulations, in action-index order after the selections.
const MANIPULATIONS: [Action; 6] = [
    Action::Rotate { positive: false },
    Action::Rotate { positive: true },
    Action::Move {
        axis: 0,
        positive: true,
    },
    Action::Move {
        axis: 0,
        positive: false,
    },
    Action::Move {
        axis: 1,
        positive: true,
    },
    Action::Move {
        axis: 1,
        positive: false,
    },
];

/// Decodes an action index: selections first (home, target if pickable, M1, M2, M3), then
/// −π/4, +π/4, +axis1, −axis1, +axis2, −axis2. Without a pickable target there are 10.
#[must_use]
pub fn decode(index: usize, target_pickable: bool) -> Option<Action> {
    let selections: &[Location] = if target_pickable {
        &[
            Location::Home,
            Location::Target,
            Location::Tool(0),
            Location::Tool(1),
            Location::Tool(2),
        ]
    } else {
        &[
            Location::Home,
            Location::Tool(0),
            Location::Tool(1),
            Location::Tool(2),
        ]
    };
    match index.checked_sub(selections.len()) {
        None => Some(Action::Select(selections[index])),
        Some(i) => MANIPULATIONS.get(i).copied(),
    }
}

/// Number of actions: 11, or 10 when the target cannot be picked.
#[must_use]
pub const fn action_count(target_pickable: bool) -> usize {
    if target_pickable { 11 } else { 10 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn action_spaces_have_eleven_and_ten_actions() {
        for pickable in [true, false] {
            let n = action_count(pickable);
            assert!((0..n).all(|i| decode(i, pickable).is_some()));
            assert!(decode(n, pickable).is_none());
        }
        assert_eq!(decode(1, true), Some(Action::Select(Location::Target)));
        assert_eq!(decode(1, false), Some(Action::Select(Location::Tool(0))));
        assert_eq!(
            decode(10, true),
            Some(Action::Move {
                axis: 1,
                positive: false
            })
        );
    }
}
