//! `RobotError`: everything that can be wrong with a config, a role map or a URDF.

use std::path::PathBuf;

use thiserror::Error;

use super::ArmSide;

/// Why a robot could not be loaded. Every variant names the file and the element at fault;
/// wrapped errors are in `source()` (print the chain, e.g. anyhow's `{:#}`).
#[derive(Debug, Error)]
pub enum RobotError {
    /// A file could not be read.
    #[error("cannot read {path}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A TOML file is malformed or has an unknown / missing / mistyped key (the message names it).
    #[error("{path}: invalid TOML")]
    Toml {
        path: PathBuf,
        #[source]
        source: toml::de::Error,
    },
    /// A TOML key has a value that parses but makes no sense.
    #[error("{path}: `{key}`: {message}")]
    Field {
        path: PathBuf,
        key: String,
        message: String,
    },
    /// The URDF is not well-formed XML / URDF.
    #[error("{path}: cannot parse URDF")]
    Urdf {
        path: PathBuf,
        #[source]
        source: urdf_rs::UrdfError,
    },
    /// The URDF parses but its tree is broken (e.g. a cycle).
    #[error("{path}: {message}")]
    Malformed { path: PathBuf, message: String },
    /// The role map names a link the URDF does not have.
    #[error("{path}: no link named `{link}` (named by the role map as {referenced_by})")]
    MissingLink {
        path: PathBuf,
        link: String,
        referenced_by: String,
    },
    /// The role map names a joint the URDF does not have.
    #[error("{path}: no joint named `{joint}` (named by the role map as {referenced_by})")]
    MissingJoint {
        path: PathBuf,
        joint: String,
        referenced_by: String,
    },
    /// An arm joint is not a revolute joint.
    #[error(
        "{path}: joint `{joint}` ({side} arm joint {index}) is {found}; arm joints must be revolute or continuous"
    )]
    NotRevolute {
        path: PathBuf,
        joint: String,
        side: ArmSide,
        index: usize,
        found: String,
    },
    /// An arm joint has no `<limit>`, or an empty / non-finite one.
    #[error(
        "{path}: joint `{joint}` has no usable <limit> (lower = {lower}, upper = {upper}); \
         arm joints need finite limits with lower < upper"
    )]
    MissingLimit {
        path: PathBuf,
        joint: String,
        lower: f64,
        upper: f64,
    },
    /// A joint's `<axis>` is zero or not finite.
    #[error("{path}: joint `{joint}` has a zero or non-finite <axis>")]
    BadAxis { path: PathBuf, joint: String },
    /// The arm joints, tool frame and role links do not form one serial chain off the body.
    #[error("{path}: {side} arm: {message}")]
    NotAChain {
        path: PathBuf,
        side: ArmSide,
        message: String,
    },
    /// The chain is serial but not spherical–revolute–spherical.
    #[error("{path}: {side} arm is not SRS: {message}")]
    NotSrs {
        path: PathBuf,
        side: ArmSide,
        message: String,
    },
    /// A role link has no usable collision shape.
    #[error("{path}: link `{link}` ({role}): {message}")]
    BadCollision {
        path: PathBuf,
        link: String,
        role: String,
        message: String,
    },
    /// The body link is not fixed to the world.
    #[error(
        "{path}: body link `{link}` must be fixed to the world, but joint `{joint}` above it moves"
    )]
    BodyNotFixed {
        path: PathBuf,
        link: String,
        joint: String,
    },
    /// The robot named by a config file's `[robot] role_map` could not be loaded.
    #[error("{config}: [robot] role_map = {role_map:?}")]
    Config {
        config: PathBuf,
        role_map: PathBuf,
        #[source]
        source: Box<RobotError>,
    },
}
