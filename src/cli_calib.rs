//! `glovemap calibrate` and `glovemap evaluate`.

use std::path::PathBuf;

use anyhow::{Context, Result};
use serde_json::json;

use glovemap::assets;
use glovemap::calibrate::{self, Calibration, Metric, Options, Problem};
use glovemap::evaluate::{robot_grasps, summarize};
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
    let options = Options {
        restarts: a.restarts,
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
        "{:>9}  {:>6}  {:>22}  {:>20}  {:>9}  {:>7}",
        "object_mm",
        "grasps",
        "distance mm (mean±std)",
        "angle ° (mean±std)",
        "worst Δd",
        "in cone"
    );
    for r in &table {
        println!(
            "{:>9}  {:>6}  {:>22}  {:>20}  {:>9.2}  {:>6.0}%",
            glove::fmt_num(r.object_mm),
            r.grasps,
            format!("{:.1} ± {:.1}", r.distance_mm.mean, r.distance_mm.std),
            format!("{:.1} ± {:.1}", r.angle_deg.mean, r.angle_deg.std),
            r.worst_error_mm,
            r.in_cone * 100.0
        );
    }
    Ok(())
}
