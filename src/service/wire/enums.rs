//! The proto's enums and the library's, each pair written once as a table
//! ([`proto_enum!`]): both directions, the names an error lists, and the
//! check of a received value come from that one table. A proto value left
//! unspecified maps to the library's default where the table says so (a
//! key left out of a scenario file), and to nothing otherwise.

use crate::service::proto;
use crate::world::{AssociationMode, CaptureRule, IdleMotion, PursuitStrategy, SensorStrategy};

/// A library enum with its proto counterpart.
pub(crate) trait ProtoEnum: Sized + Copy + PartialEq + 'static {
    /// The generated enum.
    type Proto: Copy + Into<i32> + TryFrom<i32>;
    /// The table: each library value and its proto value.
    const TABLE: &'static [(Self, Self::Proto)];
    /// What an unspecified (0) value means, if it may be sent.
    const UNSPECIFIED: Option<Self>;
    /// The proto's name of a value (`PURSUIT_STRATEGY_PAPER`).
    fn proto_name(p: Self::Proto) -> &'static str;

    /// The proto value of `self`.
    fn to_proto(self) -> Self::Proto {
        Self::TABLE
            .iter()
            .find(|(d, _)| *d == self)
            .map(|&(_, p)| p)
            .expect("every library value is in its table")
    }

    /// The library value of a received `value`, or why it is none: the
    /// message lists the values that are.
    fn from_wire(value: i32) -> Result<Self, String> {
        if value == 0 {
            if let Some(d) = Self::UNSPECIFIED {
                return Ok(d);
            }
        }
        Self::TABLE
            .iter()
            .find(|&&(_, p)| p.into() == value)
            .map(|&(d, _)| d)
            .ok_or_else(|| {
                let names: Vec<&str> = Self::TABLE
                    .iter()
                    .map(|&(_, p)| Self::proto_name(p))
                    .collect();
                match names.as_slice() {
                    [a, b] => format!("must be {a} or {b}"),
                    _ => format!("must be one of {}", names.join(", ")),
                }
            })
    }
}

/// Declares a [`ProtoEnum`] table: `library => proto` pairs, and what an
/// unspecified value means (`unspecified = Some(default)` or `None`).
macro_rules! proto_enum {
    ($domain:ty, $proto:ty, unspecified = $unspecified:expr, { $($d:expr => $p:expr),+ $(,)? }) => {
        impl $crate::service::wire::enums::ProtoEnum for $domain {
            type Proto = $proto;
            const TABLE: &'static [(Self, Self::Proto)] = &[$(($d, $p)),+];
            const UNSPECIFIED: Option<Self> = $unspecified;
            fn proto_name(p: Self::Proto) -> &'static str {
                p.as_str_name()
            }
        }
    };
}
pub(crate) use proto_enum;

proto_enum!(PursuitStrategy, proto::PursuitStrategy, unspecified = Some(PursuitStrategy::Paper), {
    PursuitStrategy::Paper => proto::PursuitStrategy::Paper,
    PursuitStrategy::Intercept => proto::PursuitStrategy::Intercept,
});

proto_enum!(CaptureRule, proto::CaptureRule, unspecified = None, {
    CaptureRule::Any => proto::CaptureRule::Any,
    CaptureRule::Observed => proto::CaptureRule::Observed,
});

proto_enum!(SensorStrategy, proto::SensorStrategy, unspecified = Some(SensorStrategy::Reward), {
    SensorStrategy::Reward => proto::SensorStrategy::Reward,
    SensorStrategy::Static => proto::SensorStrategy::Static,
    SensorStrategy::RandomWalk => proto::SensorStrategy::RandomWalk,
});

proto_enum!(IdleMotion, proto::IdleMotion, unspecified = Some(IdleMotion::Stay), {
    IdleMotion::Stay => proto::IdleMotion::Stay,
    IdleMotion::Waypoint => proto::IdleMotion::Waypoint,
    IdleMotion::Climb => proto::IdleMotion::Climb,
});

proto_enum!(AssociationMode, proto::AssociationMode, unspecified = Some(AssociationMode::KnownIds), {
    AssociationMode::KnownIds => proto::AssociationMode::KnownIds,
    AssociationMode::GatedNearest => proto::AssociationMode::GatedNearest,
});

proto_enum!(crate::plan::task::TaskKind, proto::Task, unspecified = None, {
    crate::plan::task::TaskKind::Investigate => proto::Task::Investigate,
    crate::plan::task::TaskKind::Pursue => proto::Task::Pursue,
});

#[cfg(test)]
mod tests {
    use super::*;

    fn round_trips<E: ProtoEnum + std::fmt::Debug>() {
        for &(d, p) in E::TABLE {
            assert_eq!(E::from_wire(p.into()).unwrap(), d, "{d:?}");
            assert_eq!(E::to_proto(d).into(), p.into(), "{d:?}");
        }
        assert!(E::from_wire(99).is_err());
    }

    #[test]
    fn every_table_round_trips_and_refuses_unknown_values() {
        round_trips::<PursuitStrategy>();
        round_trips::<CaptureRule>();
        round_trips::<SensorStrategy>();
        round_trips::<IdleMotion>();
        round_trips::<AssociationMode>();
        round_trips::<crate::plan::task::TaskKind>();
    }

    #[test]
    fn a_refusal_lists_the_proto_names() {
        assert_eq!(
            PursuitStrategy::from_wire(7).unwrap_err(),
            "must be PURSUIT_STRATEGY_PAPER or PURSUIT_STRATEGY_INTERCEPT"
        );
        assert_eq!(
            SensorStrategy::from_wire(9).unwrap_err(),
            "must be one of SENSOR_STRATEGY_REWARD, SENSOR_STRATEGY_STATIC, \
             SENSOR_STRATEGY_RANDOM_WALK"
        );
    }
}
