//! `glovemap calibrate` and `glovemap evaluate`.

use std::path::PathBuf;

use anyhow::{Context, Result};
use serde_json::json;

use glovemap::assets;
use glovemap::calibrate::{self, robot_theta, Calibration, Metric, Options, Problem};
use glovemap::contact::{grasp_report, ContactOptions, GraspGeometry};
use glovemap::evaluate::{robot_grasps, summarize};
use glovemap::glove::Grasp;
use glovemap::glove::{self, Profile, Session};
use glovemap::hand::Hand;

use crate::cli::BadInput;

#[derive(clap::Args, Debug)]
pub struct CalibrateArgs {
    /// Calibration session (CSV). Default: the bundled example session.
    pub session: Option<PathBuf>,
    /// Glove profile (TOML). Default: the bundled CyberGlove II profile.
    #[arg(long)]
    pub glove: Option<PathBuf>,
    /// minimax (the paper's), least-squares, or initial (no optimisation).
    #[arg(long, default_value = "minimax")]
    pub metric: String,
    /// Robot hand model.
    #[arg(long, default_value = "shadow-e-2013")]
    pub hand: String,
    /// Where to write the calibration file.
    #[arg(long, default_value = "calibration.json")]
    pub out: PathBuf,
    /// Deterministic restarts besides the initial map.
    #[arg(long, default_value_t = Options::default().restarts)]
    pub restarts: usize,
    /// Smallest angle between the pad normals the solver accepts, degrees (the
    /// paper's friction cone: 120; larger opposes the pads better).
    #[arg(long, default_value_t = Options::default().min_normal_angle_deg)]
    pub min_normal_angle: f64,
}

#[derive(clap::Args, Debug)]
pub struct GraspArgs {
    /// Calibration file (JSON).
    #[arg(long, default_value = "calibration.json")]
    pub calibration: PathBuf,
    /// Session to take the grasp from. Default: the bundled test session.
    #[arg(long)]
    pub session: Option<PathBuf>,
    /// Object length, mm: picks the grasp of this object from the session, or is
    /// the object held when --readings is given.
    #[arg(long)]
    pub object_mm: f64,
    /// Trial of that object in the session.
    #[arg(long, default_value_t = 0)]
    pub trial: u32,
    /// Raw readings instead of a session: the eight sensors, comma separated,
    /// thumb_rotation,thumb_abduction,thumb_mpj,thumb_ij,index_abduction,index_mpj,index_pij,index_dij.
    #[arg(long)]
    pub readings: Option<String>,
    /// Glove profile (TOML). Default: the bundled profile.
    #[arg(long)]
    pub glove: Option<PathBuf>,
    /// Robot hand model (needs collision geometry).
    #[arg(long, default_value = "shadow-e-2013")]
    pub hand: String,
    /// Friction coefficient μ (cone half-angle atan μ).
    #[arg(long, default_value_t = ContactOptions::default().friction)]
    pub friction: f64,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
}

#[derive(clap::Args, Debug)]
pub struct EvaluateArgs {
    /// Calibration file (JSON) from `glovemap calibrate`.
    #[arg(long, default_value = "calibration.json")]
    pub calibration: PathBuf,
    /// Test session (CSV). Default: the bundled example test session.
    pub session: Option<PathBuf>,
    /// Glove profile (TOML). Default: the bundled profile.
    #[arg(long)]
    pub glove: Option<PathBuf>,
    /// Robot hand model.
    #[arg(long, default_value = "shadow-e-2013")]
    pub hand: String,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// A session from a path, or a bundled one.
pub fn session_or(path: &Option<PathBuf>, bundled: (&str, &str)) -> Result<(Session, String)> {
    match path {
        Some(p) => Ok((Session::from_file(p)?, p.display().to_string())),
        None => Ok((Session::parse(bundled.1, bundled.0)?, bundled.0.to_string())),
    }
}

pub fn calibrate(a: CalibrateArgs) -> Result<()> {
    let metric = Metric::parse(&a.metric).ok_or_else(|| {
        BadInput(format!(
            "--metric `{}`: expected minimax, least-squares or initial",
            a.metric
        ))
    })?;
    let hand = Hand::load(&a.hand)?;
    let profile = Profile::load(a.glove.as_deref())?;
    let (session, file) = session_or(&a.session, assets::CALIBRATION_SESSION)?;
    let problem = Problem::from_session(&hand, &profile, &session, &file)?;
    crate::cli::check_min_angle(a.min_normal_angle)?;
    let options = Options {
        restarts: a.restarts,
        min_normal_angle_deg: a.min_normal_angle,
        ..Options::default()
    };
    let cal = calibrate::calibrate(&problem, &profile, metric, &options);
    print_calibration(&cal, &file);
    glovemap::files::write_atomic(&a.out, cal.to_json().as_bytes())
        .with_context(|| format!("writing {}", a.out.display()))?;
    println!("wrote {}", a.out.display());
    let outside = cal.outside_cone();
    if !outside.is_empty() {
        eprintln!(
            "glovemap: warning: the friction-cone constraint cannot be met for the grasp(s) of {} mm; the best map found was written, flagged \"cone_satisfied\": false",
            outside.iter().map(|v| glove::fmt_num(*v)).collect::<Vec<_>>().join(", ")
        );
    }
    Ok(())
}

fn print_calibration(cal: &Calibration, file: &str) {
    println!(
        "{} calibration of {} ({} grasps), hand {}, glove \"{}\"",
        cal.metric.name(),
        file,
        cal.grasps.len(),
        cal.hand,
        cal.glove
    );
    println!(
        "{:>9}  {:>9}  {:>12}  {:>7}  {:>13}",
        "object_mm", "error_mm", "normal_angle", "in_cone", "at_joint_limit"
    );
    for g in &cal.grasps {
        println!(
            "{:>9}  {:>9.3}  {:>11.1}°  {:>7}  {:>13}",
            glove::fmt_num(g.object_mm),
            g.error_mm,
            g.normal_angle_deg,
            if g.in_friction_cone { "yes" } else { "NO" },
            if g.at_joint_limit { "yes" } else { "no" }
        );
    }
    println!(
        "worst error {:.3} mm, RMS {:.3} mm, solved in {:.2} ms ({} iterations)",
        cal.worst_error_mm, cal.rms_error_mm, cal.solve_ms, cal.iterations
    );
}

pub fn evaluate(a: EvaluateArgs) -> Result<()> {
    let cal = Calibration::from_file(&a.calibration)?;
    let hand = Hand::load(&a.hand)?;
    let profile = Profile::load(a.glove.as_deref())?;
    let (session, file) = session_or(&a.session, assets::TEST_SESSION)?;
    let grasps = robot_grasps(&hand, &profile, &cal.map, &session.grasps())?;
    let table = summarize(&grasps);
    if a.json {
        let out = json!({
            "calibration": a.calibration.display().to_string(),
            "session": file,
            "metric": cal.metric.name(),
            "objects": table,
            "grasps": grasps,
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    println!(
        "{} calibration {} on {} ({} grasps)",
        cal.metric.name(),
        a.calibration.display(),
        file,
        grasps.len()
    );
    println!(
        "{:>9}  {:>6}  {:>22}  {:>20}  {:>9}  {:>7}  contact outcomes",
        "object_mm",
        "grasps",
        "distance mm (mean±std)",
        "angle ° (mean±std)",
        "worst Δd",
        "in cone"
    );
    for r in &table {
        let outcomes: Vec<String> = r
            .outcomes
            .iter()
            .filter(|(_, n)| *n > 0)
            .map(|(o, n)| format!("{} {n}", o.name()))
            .collect();
        println!(
            "{:>9}  {:>6}  {:>22}  {:>20}  {:>9.2}  {:>6.0}%  {}",
            glove::fmt_num(r.object_mm),
            r.grasps,
            format!("{:.1} ± {:.1}", r.distance_mm.mean, r.distance_mm.std),
            format!("{:.1} ± {:.1}", r.angle_deg.mean, r.angle_deg.std),
            r.worst_error_mm,
            r.in_cone * 100.0,
            outcomes.join(", ")
        );
    }
    Ok(())
}

pub fn grasp(a: GraspArgs) -> Result<()> {
    if !(a.object_mm.is_finite() && a.object_mm > 0.0) {
        return Err(BadInput(format!(
            "--object-mm {}: must be a positive length",
            a.object_mm
        ))
        .into());
    }
    if !(a.friction.is_finite() && a.friction > 0.0) {
        return Err(BadInput(format!("--friction {}: must be positive", a.friction)).into());
    }
    let cal = Calibration::from_file(&a.calibration)?;
    let hand = Hand::load(&a.hand)?;
    let profile = Profile::load(a.glove.as_deref())?;
    let geo = GraspGeometry::of_hand(&hand).ok_or_else(|| {
        BadInput(format!(
            "hand `{}` has no collision geometry for `thumb` and `ff`",
            hand.name
        ))
    })?;
    let (grasp, source) = match &a.readings {
        Some(text) => {
            let v = crate::cli::parse_list(text, "--readings")?;
            if v.len() != 8 || v.iter().any(|x| !(0.0..=255.0).contains(x)) {
                return Err(
                    BadInput("--readings: give eight raw readings of 0–255 counts".into()).into(),
                );
            }
            let g = Grasp {
                object_mm: a.object_mm,
                trial: 0,
                samples: 1,
                thumb: [v[0], v[1], v[2], v[3]],
                index: [v[4], v[5], v[6], v[7]],
                first_line: 0,
            };
            (g, "--readings".to_string())
        }
        None => {
            let (session, file) = session_or(&a.session, assets::TEST_SESSION)?;
            let g = session
                .grasps()
                .into_iter()
                .find(|g| g.object_mm == a.object_mm && g.trial == a.trial)
                .ok_or_else(|| {
                    BadInput(format!(
                        "{file}: no grasp of {} mm, trial {}",
                        a.object_mm, a.trial
                    ))
                })?;
            let source = format!("{file}, line {}", g.first_line);
            (g, source)
        }
    };
    let thumb = hand.chain("thumb")?;
    let ff = hand.chain("ff")?;
    let qf = glovemap::mapping::index_joints(&profile, ff, &grasp.index);
    let qt = robot_theta(&thumb.chain, &cal.map, &grasp.thumb);
    let options = ContactOptions {
        friction: a.friction,
        ..ContactOptions::default()
    };
    let names = (thumb.hardware_names(), ff.hardware_names());
    let r = grasp_report(
        &thumb.chain,
        &qt,
        &ff.chain,
        &qf,
        a.object_mm,
        &geo,
        (&names.0, &names.1),
        &options,
    );
    if a.json {
        println!("{}", serde_json::to_string_pretty(&r)?);
        return Ok(());
    }
    let hw = thumb.to_hardware(&qt);
    println!(
        "grasp of {} mm from {source}, {} calibration",
        glove::fmt_num(a.object_mm),
        cal.metric.name()
    );
    println!(
        "thumb  {}",
        names
            .0
            .iter()
            .zip(&hw)
            .map(|(n, v)| format!("{n} {v:+.3}"))
            .collect::<Vec<_>>()
            .join("  ")
    );
    println!(
        "ff     {}",
        names
            .1
            .iter()
            .zip(&qf)
            .map(|(n, v)| format!("{n} {v:+.3}"))
            .collect::<Vec<_>>()
            .join("  ")
    );
    println!("outcome: {}", r.outcome.name());
    println!(
        "tip distance {:.2} mm, pad distance {:.2} mm, normals {:.1}° apart",
        r.tip_distance_mm, r.pad_distance_mm, r.normal_angle_deg
    );
    for (who, c) in [("thumb", &r.thumb), ("ff", &r.finger)] {
        println!(
            "{who:>5} contact: {} ({:+.2} mm {}), pad angle {:.1}°, squeeze line {:.1}° from the normal ({} the {:.1}° cone)",
            match c.side {
                glovemap::contact::Side::Pad => "pad",
                glovemap::contact::Side::Side => "side",
                glovemap::contact::Side::Nail => "NAIL",
            },
            c.distance_mm,
            if c.distance_mm >= 0.0 { "gap" } else { "into the object" },
            c.pad_angle_deg,
            c.cone_angle_deg,
            if c.in_cone { "inside" } else { "OUTSIDE" },
            options.friction.atan().to_degrees()
        );
    }
    if r.collisions.is_empty() {
        println!("collisions: none");
    }
    for c in &r.collisions {
        println!(
            "collision: thumb {} with {}, {:.2} mm deep",
            c.thumb_link, c.other, c.depth_mm
        );
    }
    Ok(())
}
