//! The ranking strategies and the validations as users name them: one enum
//! each that the scene file, the CLI, Python and the study all read and print,
//! so the names live in one place.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::grasp_gen;

/// How the kept grasps are ordered before they are tried: the paper's criteria
/// and its two controls. Spelled `mg-goal`, `mg-start`, `mg-mean`, `random`,
/// `generated` in scene files, on the command line and in Python.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize,
)]
#[serde(rename_all = "kebab-case", try_from = "String")]
pub enum Strategy {
    /// Largest situated grasp manipulability at the start first.
    MgStart,
    /// Largest situated grasp manipulability at the goal first (the paper's choice).
    #[default]
    MgGoal,
    /// Largest mean of the two first.
    MgMean,
    /// A seeded random order (the paper's control).
    Random,
    /// Generation order.
    Generated,
}

impl Strategy {
    /// Every strategy, in the order of the paper's tables (the study's order).
    pub const ALL: [Strategy; 5] = [
        Strategy::MgStart,
        Strategy::MgGoal,
        Strategy::MgMean,
        Strategy::Random,
        Strategy::Generated,
    ];

    /// The name users write (`mg-goal`, …).
    pub fn name(self) -> &'static str {
        match self {
            Strategy::MgStart => "mg-start",
            Strategy::MgGoal => "mg-goal",
            Strategy::MgMean => "mg-mean",
            Strategy::Random => "random",
            Strategy::Generated => "generated",
        }
    }

    /// The row label of the paper's tables.
    pub fn paper_name(self) -> &'static str {
        match self {
            Strategy::MgStart => "m_g at start",
            Strategy::MgGoal => "m_g at goal",
            Strategy::MgMean => "avg. m_g",
            Strategy::Random => "random (control)",
            Strategy::Generated => "generation order",
        }
    }

    /// The grasp generator's ordering; `seed` seeds the random one.
    pub fn ranking(self, seed: u64) -> grasp_gen::Strategy {
        match self {
            Strategy::MgStart => grasp_gen::Strategy::MgStart,
            Strategy::MgGoal => grasp_gen::Strategy::MgGoal,
            Strategy::MgMean => grasp_gen::Strategy::MgMean,
            Strategy::Random => grasp_gen::Strategy::Random(seed),
            Strategy::Generated => grasp_gen::Strategy::Generated,
        }
    }

    /// The accepted spellings, for error messages (the default first).
    pub fn names() -> String {
        [
            Strategy::MgGoal,
            Strategy::MgStart,
            Strategy::MgMean,
            Strategy::Random,
            Strategy::Generated,
        ]
        .map(Strategy::name)
        .join(", ")
    }
}

impl fmt::Display for Strategy {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An unknown strategy name.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown strategy `{0}` ({names})", names = Strategy::names())]
pub struct UnknownStrategy(pub String);

impl TryFrom<String> for Strategy {
    type Error = UnknownStrategy;

    fn try_from(s: String) -> Result<Self, Self::Error> {
        s.parse()
    }
}

impl FromStr for Strategy {
    type Err = UnknownStrategy;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| UnknownStrategy(s.to_string()))
    }
}

/// Which checks a grasp passes before it is ranked. Spelled `full` and `paper`.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize,
)]
#[serde(rename_all = "kebab-case", try_from = "String")]
pub enum Validation {
    /// The paper's Algorithms 1 and 2 and the task's straight moves at both
    /// ends (pre-grasp, approach and lift at the start; lowering, release and
    /// retreat at the goal), with the hand open or closed as it moves: a kept
    /// grasp is one whose only open question is the reach and transport search.
    #[default]
    Full,
    /// The paper's Algorithms 1 and 2 only: a collision-free IK solution of the
    /// grasp at the goal and at the start.
    Paper,
}

impl Validation {
    /// Both, the default first.
    pub const ALL: [Validation; 2] = [Validation::Full, Validation::Paper];

    /// The name users write.
    pub fn name(self) -> &'static str {
        match self {
            Validation::Full => "full",
            Validation::Paper => "paper",
        }
    }
}

impl fmt::Display for Validation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An unknown validation name.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown validation `{0}` (full, paper)")]
pub struct UnknownValidation(pub String);

impl TryFrom<String> for Validation {
    type Error = UnknownValidation;

    fn try_from(s: String) -> Result<Self, Self::Error> {
        s.parse()
    }
}

impl FromStr for Validation {
    type Err = UnknownValidation;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| UnknownValidation(s.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_through_fromstr_serde_and_display() {
        for s in Strategy::ALL {
            assert_eq!(s.name().parse::<Strategy>(), Ok(s));
            assert_eq!(s.to_string(), s.name());
            let json = serde_json::to_string(&s).unwrap();
            assert_eq!(json, format!("\"{}\"", s.name()));
            assert_eq!(serde_json::from_str::<Strategy>(&json).unwrap(), s);
        }
        let e = "mg_goal".parse::<Strategy>().unwrap_err();
        assert_eq!(
            e.to_string(),
            "unknown strategy `mg_goal` (mg-goal, mg-start, mg-mean, random, generated)"
        );
        for v in Validation::ALL {
            assert_eq!(v.name().parse::<Validation>(), Ok(v));
            let json = serde_json::to_string(&v).unwrap();
            assert_eq!(serde_json::from_str::<Validation>(&json).unwrap(), v);
        }
        assert_eq!(Validation::default(), Validation::Full);
        let e = "strict".parse::<Validation>().unwrap_err();
        assert_eq!(e.to_string(), "unknown validation `strict` (full, paper)");
    }
}
