//! The calibration file (FORMATS.md).

use super::{CalibError, Calibration, GraspReport, Metric};
use crate::mapping::ThumbMap;

/// The format tag of a calibration file.
pub const CALIBRATION_FORMAT: &str = "glovemap-calibration/1";

#[derive(serde::Serialize, serde::Deserialize)]
struct MapJson {
    #[serde(rename = "A")]
    a: [[f64; 4]; 5],
    b: [f64; 4],
}

#[derive(serde::Serialize, serde::Deserialize)]
struct CalibrationJson {
    format: String,
    metric: String,
    hand: String,
    glove: String,
    #[serde(rename = "A")]
    a: [[f64; 4]; 5],
    b: [f64; 4],
    initial: MapJson,
    worst_error_mm: f64,
    rms_error_mm: f64,
    grasps: Vec<GraspReport>,
    solve_ms: f64,
    #[serde(default)]
    iterations: usize,
    #[serde(default)]
    cone_satisfied: bool,
}

impl Calibration {
    /// The calibration file of FORMATS.md, as pretty JSON.
    pub fn to_json(&self) -> String {
        let j = CalibrationJson {
            format: CALIBRATION_FORMAT.into(),
            metric: self.metric.name().into(),
            hand: self.hand.clone(),
            glove: self.glove.clone(),
            a: self.map.a,
            b: self.map.b,
            initial: MapJson {
                a: self.initial.a,
                b: self.initial.b,
            },
            worst_error_mm: self.worst_error_mm,
            rms_error_mm: self.rms_error_mm,
            grasps: self.grasps.clone(),
            solve_ms: self.solve_ms,
            iterations: self.iterations,
            cone_satisfied: self.grasps.iter().all(|g| g.in_friction_cone),
        };
        // Serialising plain numbers and strings cannot fail.
        serde_json::to_string_pretty(&j).unwrap_or_default() + "\n"
    }

    /// Reads a calibration file's text; `file` names it in errors.
    pub fn from_json(text: &str, file: &str) -> Result<Calibration, CalibError> {
        let ferr = |field: &str, message: String| CalibError::File {
            file: file.into(),
            field: field.into(),
            message,
        };
        let j: CalibrationJson = serde_json::from_str(text).map_err(|e| {
            ferr(
                "(json)",
                format!("line {} column {}: {e}", e.line(), e.column()),
            )
        })?;
        if j.format != CALIBRATION_FORMAT {
            return Err(ferr(
                "format",
                format!("is `{}`, expected `{CALIBRATION_FORMAT}`", j.format),
            ));
        }
        let metric = Metric::parse(&j.metric).ok_or_else(|| {
            ferr(
                "metric",
                format!("`{}` is not minimax, least-squares or initial", j.metric),
            )
        })?;
        let map = ThumbMap { a: j.a, b: j.b };
        if !map.is_finite() {
            return Err(ferr("A/b", "every entry must be a finite number".into()));
        }
        if !map.has_structure() {
            return Err(ferr("A", "must have the structure of paper Eq. 9 (zeros in column 4 of rows 1–4 and columns 1–3 of row 5)".into()));
        }
        Ok(Calibration {
            metric,
            hand: j.hand,
            glove: j.glove,
            map,
            initial: ThumbMap {
                a: j.initial.a,
                b: j.initial.b,
            },
            worst_error_mm: j.worst_error_mm,
            rms_error_mm: j.rms_error_mm,
            grasps: j.grasps,
            solve_ms: j.solve_ms,
            iterations: j.iterations,
            search: super::Search::default(),
        })
    }

    /// Reads a calibration file.
    pub fn from_file(path: &std::path::Path) -> Result<Calibration, CalibError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| CalibError::File {
            file: file.clone(),
            field: "(file)".into(),
            message: e.to_string(),
        })?;
        Calibration::from_json(&text, &file)
    }
}
