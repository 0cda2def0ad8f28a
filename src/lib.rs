//! glovemap: teleoperate the thumb of a Shadow Hand from a CyberGlove II.
//!
//! The core (kinematics, hands, glove, map, calibrator, contact, simulation) is
//! pure: f64, no GPU, window or UI dependency. See `ARCHITECTURE.md`.
#![warn(missing_docs)]

pub mod assets;
pub mod calibrate;
pub mod conic;
pub mod contact;
pub mod evaluate;
pub mod files;
pub mod glove;
pub mod hand;
pub mod kinematics;
pub mod mapping;
pub mod pinch;
pub mod plot;
pub mod render;
pub mod scene;
pub mod scenes;
pub mod sim;
pub mod stream;
pub mod stream_io;
pub mod study;
pub mod viewer;
pub mod workspace;
