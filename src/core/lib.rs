//! glovemap's core: the thumb of a Shadow Hand driven from a CyberGlove II.
//!
//! Pure: f64 throughout (glam for 3D, nalgebra for linear algebra, parry3d for
//! geometry), no GPU, window, UI or command-line dependency. The layers above
//! (`glovemap-scene`, `glovemap-render`, `glovemap-io`, `glovemap-viewer`, the
//! `glovemap` command line) depend on it, never the reverse. See
//! `ARCHITECTURE.md`.
#![warn(missing_docs)]

pub mod assets;
pub mod calibrate;
mod conic;
pub mod contact;
pub mod cyberglove;
pub mod error;
pub mod evaluate;
pub mod files;
pub mod glove;
pub mod hand;
pub mod kinematics;
pub mod mapping;
pub mod pinch;
pub mod pose;
pub mod record;
pub mod shadow;
pub mod sim;
pub mod stream;
pub mod study;
pub mod urdf;
pub mod visual;
pub mod workspace;
