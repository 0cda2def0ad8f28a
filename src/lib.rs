//! glovemap: teleoperate the thumb of a Shadow Hand from a CyberGlove II.
//!
//! This crate is the application: the `glovemap` command line, and this
//! facade over the layers it is built from, each its own crate (see
//! `ARCHITECTURE.md`):
//!
//! - [`core`] items, re-exported at the top: kinematics, hands, glove, map,
//!   calibrator, contact, simulation, the stream's pipeline, the study. Pure.
//! - [`scene`]: what to draw, the paper's figures, raster charts.
//! - [`render`]: wgpu, headless or into the viewer.
//! - [`io`]: the stream's sockets and clocks.
//! - [`viewer`]: the interactive window.
#![warn(missing_docs)]

pub use glovemap_core as core;
pub use glovemap_core::{
    assets, calibrate, conic, contact, error, evaluate, files, glove, hand, kinematics, mapping,
    pinch, pose, sim, stream, study, workspace,
};
pub use glovemap_io as io;
pub mod report;
pub use glovemap_render as render;
pub use glovemap_scene as scene;
pub use glovemap_viewer as viewer;
