//! The log's channels: topic names, schema names and the embedded jsonschema text. Every channel
//! uses message encoding `json` and schema encoding `jsonschema`.

/// MCAP message encoding of every channel.
pub const MESSAGE_ENCODING: &str = "json";
/// MCAP schema encoding of every schema.
pub const SCHEMA_ENCODING: &str = "jsonschema";
/// Name of the metadata record holding the run's end status and config.
pub const RUN_METADATA: &str = "wair.run";
/// Value of the `format` key of [`RUN_METADATA`]; bumped when the layout changes incompatibly.
pub const FORMAT: &str = "wair-log/1";

/// A channel of the log.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Topic {
    /// `/tf`, `foxglove.FrameTransforms`: world → slope → body → links.
    Tf,
    /// `/scene`, `foxglove.SceneUpdate`: slope, links, feet, GRF and thrust arrows, plan.
    Scene,
    /// `/grf`, `wair.Grf`: measured GRF per foot ([`crate::GrfSample`]).
    Grf,
    /// `/cone_use`, `wair.ConeUse`: friction-cone use per foot ([`crate::ConeSample`]).
    ConeUse,
    /// `/thrust`, `wair.Thrust` ([`crate::ThrustSample`]).
    Thrust,
    /// `/joints`, `wair.Joints` ([`crate::JointSample`]).
    Joints,
    /// `/body`, `wair.Body` ([`crate::BodySample`]).
    Body,
    /// `/mpc`, `wair.Mpc` ([`crate::MpcSample`]).
    Mpc,
    /// `/plan`, `wair.Plan` ([`crate::PlanSample`]).
    Plan,
}

impl Topic {
    /// All topics, in channel registration order.
    pub const ALL: [Topic; 9] = [
        Topic::Tf,
        Topic::Scene,
        Topic::Grf,
        Topic::ConeUse,
        Topic::Thrust,
        Topic::Joints,
        Topic::Body,
        Topic::Mpc,
        Topic::Plan,
    ];

    /// Index into [`Topic::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// The MCAP topic, e.g. `/grf`.
    pub fn name(self) -> &'static str {
        match self {
            Topic::Tf => "/tf",
            Topic::Scene => "/scene",
            Topic::Grf => "/grf",
            Topic::ConeUse => "/cone_use",
            Topic::Thrust => "/thrust",
            Topic::Joints => "/joints",
            Topic::Body => "/body",
            Topic::Mpc => "/mpc",
            Topic::Plan => "/plan",
        }
    }

    /// The schema name, e.g. `foxglove.SceneUpdate` or `wair.Grf`.
    pub fn schema_name(self) -> &'static str {
        match self {
            Topic::Tf => "foxglove.FrameTransforms",
            Topic::Scene => "foxglove.SceneUpdate",
            Topic::Grf => "wair.Grf",
            Topic::ConeUse => "wair.ConeUse",
            Topic::Thrust => "wair.Thrust",
            Topic::Joints => "wair.Joints",
            Topic::Body => "wair.Body",
            Topic::Mpc => "wair.Mpc",
            Topic::Plan => "wair.Plan",
        }
    }

    /// The jsonschema text embedded in the file.
    pub fn schema_text(self) -> &'static str {
        match self {
            Topic::Tf => include_str!("../schemas/FrameTransforms.json"),
            Topic::Scene => include_str!("../schemas/SceneUpdate.json"),
            Topic::Grf => include_str!("../schemas/Grf.json"),
            Topic::ConeUse => include_str!("../schemas/ConeUse.json"),
            Topic::Thrust => include_str!("../schemas/Thrust.json"),
            Topic::Joints => include_str!("../schemas/Joints.json"),
            Topic::Body => include_str!("../schemas/Body.json"),
            Topic::Mpc => include_str!("../schemas/Mpc.json"),
            Topic::Plan => include_str!("../schemas/Plan.json"),
        }
    }

    /// The topic with MCAP name `name`, if it is one of the log's.
    pub fn from_name(name: &str) -> Option<Topic> {
        Topic::ALL.into_iter().find(|t| t.name() == name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schemas_are_json_titled_with_their_schema_name() {
        for t in Topic::ALL {
            let v: serde_json::Value =
                serde_json::from_str(t.schema_text()).unwrap_or_else(|e| panic!("{}: {e}", t.name()));
            assert_eq!(v["title"], t.schema_name(), "{}", t.name());
            assert_eq!(v["type"], "object");
            assert_eq!(Topic::from_name(t.name()), Some(t));
            assert_eq!(Topic::ALL[t.index()], t);
        }
    }
}
