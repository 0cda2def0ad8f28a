//! The CyberGlove II: sensor names, session recordings (CSV) and glove profiles
//! (TOML), read and written as docs/FORMATS.md says. Every bad input is answered by an
//! error that names the file, the line and the column.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use serde::Deserialize;

use crate::files::{read_text, toml_position};

/// The thumb sensors, in the paper's order β1..β4.
pub const THUMB_SENSORS: [&str; 4] = ["thumb_rotation", "thumb_abduction", "thumb_mpj", "thumb_ij"];
/// The index sensors, driving FFJ4, FFJ3, FFJ2, FFJ1.
pub const INDEX_SENSORS: [&str; 4] = ["index_abduction", "index_mpj", "index_pij", "index_dij"];
/// The eight sensors glovemap uses: thumb then index.
pub const SENSORS: [&str; 8] = [
    "thumb_rotation",
    "thumb_abduction",
    "thumb_mpj",
    "thumb_ij",
    "index_abduction",
    "index_mpj",
    "index_pij",
    "index_dij",
];
/// The format tag of a glove profile.
pub const GLOVE_FORMAT: &str = "glovemap-glove/1";
/// The first line glovemap writes in a session file.
pub const SESSION_MAGIC: &str = "# glovemap session v1";
/// Raw readings are 8-bit counts.
pub const RAW_MAX: f64 = 255.0;

/// The bundled default profile.
pub const DEFAULT_PROFILE: &str = include_str!("../../assets/gloves/cyberglove2-manual.toml");
/// Where the bundled default profile lives in the repository.
pub const DEFAULT_PROFILE_PATH: &str = "assets/gloves/cyberglove2-manual.toml";

/// Errors reading glove files.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GloveError {
    /// The file could not be read or written.
    #[error("{file}: {source}")]
    Io {
        /// The file.
        file: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// A value in a session is not acceptable.
    #[error("{file}:{line}: column {column} (`{field}`): {message}")]
    Cell {
        /// The file.
        file: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// The column's name.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// Something about a whole line or the whole file.
    #[error("{file}:{line}: {message}")]
    Line {
        /// The file.
        file: String,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A profile that did not parse.
    #[error("{file}:{line}:{column}: {message}")]
    Syntax {
        /// The file.
        file: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What is wrong.
        message: String,
    },
    /// A profile value that is not acceptable.
    #[error("{file}: field `{field}`: {message}")]
    Field {
        /// The file.
        file: String,
        /// The field (`sensor.thumb_mpj.gain`).
        field: String,
        /// What is wrong.
        message: String,
    },
}

/// One row of a session: one glove sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// 1-based line in the file it came from (0 if made in memory).
    pub line: usize,
    /// Length of the grasped object, mm.
    pub object_mm: f64,
    /// Trial (repeat) of that object.
    pub trial: u32,
    /// The sample index or time stamp.
    pub sample: f64,
    /// The readings, aligned with [`Session::sensors`].
    pub readings: Vec<f64>,
}

/// A recording of the calibration or test protocol.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Session {
    /// Comment lines before the header (without the leading `#`).
    pub comments: Vec<String>,
    /// Sensor columns, in file order (at least the eight of [`SENSORS`]).
    pub sensors: Vec<String>,
    /// Whether the file had a `trial` column.
    pub has_trial: bool,
    /// Whether the time column is `t_s` (seconds) rather than `sample`.
    pub time_in_seconds: bool,
    /// The samples.
    pub rows: Vec<Row>,
}

/// One grasp: the mean of the samples sharing `object_mm` and `trial`.
#[derive(Debug, Clone, PartialEq)]
pub struct Grasp {
    /// Object length, mm.
    pub object_mm: f64,
    /// Trial number.
    pub trial: u32,
    /// How many samples were averaged.
    pub samples: usize,
    /// Mean thumb readings β̄ (counts), in [`THUMB_SENSORS`] order.
    pub thumb: [f64; 4],
    /// Mean index readings (counts), in [`INDEX_SENSORS`] order.
    pub index: [f64; 4],
    /// Line of its first sample.
    pub first_line: usize,
}

/// The eight sensors' readings of one glove sample, in [`SENSORS`] order.
pub type Readings = [f64; 8];

fn sensor_known(name: &str) -> bool {
    // Other CyberGlove sensors may be present: accept any lower-case identifier.
    !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
}

impl Grasp {
    /// The eight mean readings in [`SENSORS`] order (thumb, then index).
    pub fn readings(&self) -> Readings {
        let (t, i) = (self.thumb, self.index);
        [t[0], t[1], t[2], t[3], i[0], i[1], i[2], i[3]]
    }
}

/// Grasps of different objects closer than this on every sensor (counts)
/// are one pose: see [`alike_grasps`].
pub const ALIKE_GRASP_COUNTS: f64 = 2.0;

/// The pairs of grasps (indices into `grasps`) of different objects whose
/// mean readings are one pose, every sensor within [`ALIKE_GRASP_COUNTS`]:
/// a hand at rest recorded as grasps, or one pinch recorded under two
/// objects. The calibration cannot tell such objects apart.
pub fn alike_grasps(grasps: &[Grasp]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    for (i, a) in grasps.iter().enumerate() {
        for (j, b) in grasps.iter().enumerate().skip(i + 1) {
            let (ra, rb) = (a.readings(), b.readings());
            if a.object_mm != b.object_mm
                && (0..8).all(|k| (ra[k] - rb[k]).abs() <= ALIKE_GRASP_COUNTS)
            {
                out.push((i, j));
            }
        }
    }
    out
}

/// [`alike_grasps`] in words, for a warning, or `None` when there are none.
pub fn alike_grasps_warning(grasps: &[Grasp]) -> Option<String> {
    let pairs = alike_grasps(grasps);
    if pairs.is_empty() {
        return None;
    }
    let named: Vec<String> = pairs
        .iter()
        .take(4)
        .map(|&(i, j)| {
            format!(
                "{} and {} mm",
                fmt_num(grasps[i].object_mm),
                fmt_num(grasps[j].object_mm)
            )
        })
        .collect();
    Some(format!(
        "the grasps of {}{} have the same readings (every sensor within {} counts): a hand at rest recorded as a grasp, one pinch recorded twice, or objects too close in size for the glove? A calibration cannot tell those objects apart",
        named.join(", "),
        if pairs.len() > 4 { ", …" } else { "" },
        fmt_num(ALIKE_GRASP_COUNTS)
    ))
}

impl Session {
    /// Reads a session file.
    pub fn from_file(path: &Path) -> Result<Session, GloveError> {
        let (text, file) =
            read_text(path).map_err(|(file, source)| GloveError::Io { file, source })?;
        Session::parse(&text, &file)
    }

    /// Parses the text of a session; `file` names it in errors.
    pub fn parse(text: &str, file: &str) -> Result<Session, GloveError> {
        // A byte-order mark (spreadsheets write one) is not part of the header.
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let line_err = |line: usize, message: String| GloveError::Line {
            file: file.to_string(),
            line,
            message,
        };
        let mut comments = Vec::new();
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim_end_matches('\r')));
        // Comments, then the header.
        let (header_line, header) = loop {
            match lines.next() {
                None => {
                    return Err(line_err(
                        1,
                        "no header row: the file is empty or only comments".into(),
                    ))
                }
                Some((_, l)) if l.trim().is_empty() => continue,
                Some((_, l)) if l.trim_start().starts_with('#') => {
                    comments.push(l.trim_start().trim_start_matches('#').trim().to_string());
                }
                Some((n, l)) => break (n, l),
            }
        };
        let names: Vec<String> = header.split(',').map(|s| s.trim().to_string()).collect();
        let mut seen = BTreeMap::new();
        for (i, n) in names.iter().enumerate() {
            if n.is_empty() {
                return Err(GloveError::Cell {
                    file: file.into(),
                    line: header_line,
                    column: i + 1,
                    field: String::new(),
                    message: "empty column name in the header".into(),
                });
            }
            if seen.insert(n.clone(), i).is_some() {
                return Err(GloveError::Cell {
                    file: file.into(),
                    line: header_line,
                    column: i + 1,
                    field: n.clone(),
                    message: "column named twice in the header".into(),
                });
            }
        }
        let find = |n: &str| seen.get(n).copied();
        let Some(c_object) = find("object_mm") else {
            return Err(line_err(
                header_line,
                "header has no `object_mm` column".into(),
            ));
        };
        let c_trial = find("trial");
        let (c_time, time_in_seconds) = match (find("sample"), find("t_s")) {
            (Some(c), _) => (c, false),
            (None, Some(c)) => (c, true),
            (None, None) => {
                return Err(line_err(
                    header_line,
                    "header has neither a `sample` nor a `t_s` column".into(),
                ))
            }
        };
        for s in SENSORS {
            if find(s).is_none() {
                return Err(line_err(
                    header_line,
                    format!("header has no `{s}` column (required sensor)"),
                ));
            }
        }
        let mut sensor_cols = Vec::new();
        for (i, n) in names.iter().enumerate() {
            if i == c_object || Some(i) == c_trial || i == c_time || n == "t_s" || n == "sample" {
                continue;
            }
            if !sensor_known(n) {
                return Err(GloveError::Cell {
                    file: file.into(),
                    line: header_line,
                    column: i + 1,
                    field: n.clone(),
                    message: "not a sensor name (lower case letters, digits and `_`)".into(),
                });
            }
            sensor_cols.push(i);
        }
        let mut rows = Vec::new();
        for (n, l) in lines {
            if l.trim().is_empty() {
                continue;
            }
            if l.trim_start().starts_with('#') {
                return Err(line_err(
                    n,
                    "comment lines may only precede the header".into(),
                ));
            }
            let cells: Vec<&str> = l.split(',').map(str::trim).collect();
            if cells.len() != names.len() {
                return Err(line_err(
                    n,
                    format!(
                        "has {} fields, the header names {}",
                        cells.len(),
                        names.len()
                    ),
                ));
            }
            let num = |c: usize| -> Result<f64, GloveError> {
                let cell = cells[c];
                let err = |m: String| GloveError::Cell {
                    file: file.into(),
                    line: n,
                    column: c + 1,
                    field: names[c].clone(),
                    message: m,
                };
                let v: f64 = cell
                    .parse()
                    .map_err(|_| err(format!("`{cell}` is not a number")))?;
                if !v.is_finite() {
                    return Err(err(format!("`{cell}` is not a finite number")));
                }
                Ok(v)
            };
            let cell_err = |c: usize, m: String| GloveError::Cell {
                file: file.into(),
                line: n,
                column: c + 1,
                field: names[c].clone(),
                message: m,
            };
            let object_mm = num(c_object)?;
            if object_mm <= 0.0 || object_mm > MAX_OBJECT_MM {
                return Err(cell_err(
                    c_object,
                    format!(
                        "object length {object_mm} mm must be > 0 and at most {MAX_OBJECT_MM} mm (a pinch)"
                    ),
                ));
            }
            let trial = match c_trial {
                Some(c) => {
                    let v = num(c)?;
                    if v < 0.0 || v.fract() != 0.0 || v > f64::from(u32::MAX) {
                        return Err(cell_err(
                            c,
                            format!("trial `{}` must be a whole number ≥ 0", cells[c]),
                        ));
                    }
                    v as u32
                }
                None => 0,
            };
            let sample = num(c_time)?;
            let mut readings = Vec::with_capacity(sensor_cols.len());
            for &c in &sensor_cols {
                let v = num(c)?;
                if !(0.0..=RAW_MAX).contains(&v) {
                    return Err(cell_err(c, format!("reading {v} is outside 0–255 counts")));
                }
                readings.push(v);
            }
            rows.push(Row {
                line: n,
                object_mm,
                trial,
                sample,
                readings,
            });
        }
        if rows.is_empty() {
            return Err(line_err(
                header_line,
                "the session has a header but no rows".into(),
            ));
        }
        Ok(Session {
            comments,
            sensors: sensor_cols.iter().map(|&c| names[c].clone()).collect(),
            has_trial: c_trial.is_some(),
            time_in_seconds,
            rows,
        })
    }

    /// A session in memory with the eight sensors, from frames.
    pub fn from_frames(comments: Vec<String>, grasps: &[(f64, u32, Vec<Readings>)]) -> Session {
        let mut rows = Vec::new();
        for (object_mm, trial, frames) in grasps {
            for (k, f) in frames.iter().enumerate() {
                rows.push(Row {
                    line: 0,
                    object_mm: *object_mm,
                    trial: *trial,
                    sample: k as f64,
                    readings: f.to_vec(),
                });
            }
        }
        Session {
            comments,
            sensors: SENSORS.iter().map(|s| s.to_string()).collect(),
            has_trial: true,
            time_in_seconds: false,
            rows,
        }
    }

    /// Column index of a sensor in [`Row::readings`].
    pub fn sensor_index(&self, name: &str) -> Option<usize> {
        self.sensors.iter().position(|s| s == name)
    }

    /// The eight used readings of a row, in [`SENSORS`] order.
    pub fn readings_of(&self, row: &Row) -> Readings {
        let mut f = [0.0; 8];
        for (k, s) in SENSORS.iter().enumerate() {
            if let Some(i) = self.sensor_index(s) {
                f[k] = row.readings[i];
            }
        }
        f
    }

    /// The grasps, in order of first appearance, each the mean of its samples
    /// (linear in the rows: grasps are found by key, not by search).
    pub fn grasps(&self) -> Vec<Grasp> {
        let mut out: Vec<(Grasp, [f64; 8])> = Vec::new();
        let mut index: std::collections::HashMap<(u64, u32), usize> =
            std::collections::HashMap::new();
        for row in &self.rows {
            let f = self.readings_of(row);
            // object_mm is finite and positive (the parser checks), so its
            // bits are a faithful key.
            let key = (row.object_mm.to_bits(), row.trial);
            let pos = index.get(&key).copied();
            if pos.is_none() {
                index.insert(key, out.len());
            }
            let (g, sum) = match pos {
                Some(p) => &mut out[p],
                None => {
                    out.push((
                        Grasp {
                            object_mm: row.object_mm,
                            trial: row.trial,
                            samples: 0,
                            thumb: [0.0; 4],
                            index: [0.0; 4],
                            first_line: row.line,
                        },
                        [0.0; 8],
                    ));
                    let last = out.len() - 1;
                    &mut out[last]
                }
            };
            g.samples += 1;
            for k in 0..8 {
                sum[k] += f[k];
            }
        }
        out.into_iter()
            .map(|(mut g, sum)| {
                let n = g.samples as f64;
                for k in 0..4 {
                    g.thumb[k] = sum[k] / n;
                    g.index[k] = sum[k + 4] / n;
                }
                g
            })
            .collect()
    }

    /// The session as CSV text (docs/FORMATS.md), comments first.
    pub fn to_csv(&self) -> String {
        let mut s = String::new();
        if self.comments.first().map(String::as_str) != Some(&SESSION_MAGIC[2..]) {
            s.push_str(SESSION_MAGIC);
            s.push('\n');
        }
        for c in &self.comments {
            let _ = writeln!(s, "# {c}");
        }
        s.push_str("object_mm");
        if self.has_trial {
            s.push_str(",trial");
        }
        s.push_str(if self.time_in_seconds {
            ",t_s"
        } else {
            ",sample"
        });
        for n in &self.sensors {
            s.push(',');
            s.push_str(n);
        }
        s.push('\n');
        for r in &self.rows {
            let _ = write!(s, "{}", fmt_num(r.object_mm));
            if self.has_trial {
                let _ = write!(s, ",{}", r.trial);
            }
            let _ = write!(s, ",{}", fmt_num(r.sample));
            for v in &r.readings {
                let _ = write!(s, ",{}", fmt_num(*v));
            }
            s.push('\n');
        }
        s
    }
}

/// Shortest round-trip text of a number (integers without a decimal point).
pub fn fmt_num(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() < 1e15 {
        format!("{}", v as i64)
    } else {
        format!("{v}")
    }
}

/// The smallest gain a profile may give, rad/count (a quarter turn over 1.5
/// million counts: far below any glove, far above what divides to infinity).
pub const MIN_GAIN: f64 = 1e-6;
/// The largest gain a profile may give, rad/count.
pub const MAX_GAIN: f64 = 1.0;
/// The largest offset a profile may give, counts.
pub const MAX_OFFSET: f64 = 10_000.0;
/// The longest object a session may pinch, mm.
pub const MAX_OBJECT_MM: f64 = 500.0;

/// Linear calibration of one sensor: `angle = gain · (raw − offset)`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorCal {
    /// Radians per count.
    pub gain: f64,
    /// Counts.
    pub offset: f64,
}

impl SensorCal {
    /// The angle of a raw reading.
    pub fn angle(&self, raw: f64) -> f64 {
        self.gain * (raw - self.offset)
    }
    /// The raw reading of an angle.
    pub fn raw(&self, angle: f64) -> f64 {
        angle / self.gain + self.offset
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawProfile {
    format: String,
    name: String,
    #[serde(default)]
    sensor: BTreeMap<String, SensorCal>,
}

/// A glove profile: the manual's per-sensor calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    /// Its name, carried into calibration files.
    pub name: String,
    /// Every sensor the file calibrates (the eight of [`SENSORS`]).
    pub sensors: BTreeMap<String, SensorCal>,
}

impl Profile {
    /// A digest of the eight sensors' tables (gain and offset, exact bits;
    /// FNV-1a, 16 hex digits): two profiles with one name but other tables
    /// (two operators' gloves from one Shadow file) differ by it.
    pub fn digest(&self) -> String {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for name in SENSORS {
            let c = self.sensors.get(name).copied().unwrap_or(SensorCal {
                gain: f64::NAN,
                offset: f64::NAN,
            });
            for v in [c.gain, c.offset] {
                for byte in v.to_bits().to_le_bytes() {
                    h ^= u64::from(byte);
                    h = h.wrapping_mul(0x0100_0000_01b3);
                }
            }
        }
        format!("{h:016x}")
    }

    /// The bundled CyberGlove II profile.
    pub fn bundled() -> Result<Profile, GloveError> {
        Profile::parse(DEFAULT_PROFILE, DEFAULT_PROFILE_PATH)
    }

    /// Loads a profile file, or the bundled one for `None`.
    pub fn load(path: Option<&Path>) -> Result<Profile, GloveError> {
        match path {
            None => Profile::bundled(),
            Some(p) => Profile::from_file(p),
        }
    }

    /// Reads a profile file.
    pub fn from_file(path: &Path) -> Result<Profile, GloveError> {
        let (text, file) =
            read_text(path).map_err(|(file, source)| GloveError::Io { file, source })?;
        Profile::parse(&text, &file)
    }

    /// Parses a profile; `file` names it in errors.
    pub fn parse(text: &str, file: &str) -> Result<Profile, GloveError> {
        let raw: RawProfile = toml::from_str(text).map_err(|e| {
            let (line, column, message) = toml_position(text, &e);
            GloveError::Syntax {
                file: file.into(),
                line,
                column,
                message,
            }
        })?;
        let field = |f: String, m: String| GloveError::Field {
            file: file.into(),
            field: f,
            message: m,
        };
        if raw.format != GLOVE_FORMAT {
            return Err(field(
                "format".into(),
                format!("is `{}`, expected `{GLOVE_FORMAT}`", raw.format),
            ));
        }
        // The format has one table per sensor of the eight: another name is
        // a typo (`thumb_mjp`) that would otherwise only show as a missing
        // sensor, or a table nothing reads.
        if let Some(other) = raw.sensor.keys().find(|k| !SENSORS.contains(&k.as_str())) {
            return Err(field(
                format!("sensor.{other}"),
                format!("not one of the eight sensors ({})", SENSORS.join(", ")),
            ));
        }
        for s in SENSORS {
            let Some(c) = raw.sensor.get(s) else {
                return Err(field(
                    format!("sensor.{s}"),
                    "missing: the profile must calibrate all eight sensors".into(),
                ));
            };
            if !(c.gain.is_finite() && (MIN_GAIN..=MAX_GAIN).contains(&c.gain.abs())) {
                return Err(field(
                    format!("sensor.{s}.gain"),
                    format!(
                        "{} rad/count: a gain must be between {MIN_GAIN} and {MAX_GAIN} in size (a CyberGlove's is about 0.01)",
                        c.gain
                    ),
                ));
            }
            if !(c.offset.is_finite() && c.offset.abs() <= MAX_OFFSET) {
                return Err(field(
                    format!("sensor.{s}.offset"),
                    format!(
                        "{} counts: must be finite and at most {MAX_OFFSET} in size",
                        c.offset
                    ),
                ));
            }
        }
        Ok(Profile {
            name: raw.name,
            sensors: raw.sensor,
        })
    }

    /// The calibration of a sensor that [`Profile::parse`] guaranteed.
    pub fn cal(&self, sensor: &str) -> SensorCal {
        self.sensors.get(sensor).copied().unwrap_or(SensorCal {
            gain: 1.0,
            offset: 0.0,
        })
    }

    /// The four index-finger angles (FFJ4, FFJ3, FFJ2, FFJ1 in that order, before
    /// clamping) from the index readings.
    pub fn index_angles(&self, index: &[f64; 4]) -> [f64; 4] {
        let mut out = [0.0; 4];
        for k in 0..4 {
            out[k] = self.cal(INDEX_SENSORS[k]).angle(index[k]);
        }
        out
    }

    /// The four human thumb angles (RT, ABD, MPJ, IJ) per the manual's calibration.
    pub fn thumb_angles(&self, thumb: &[f64; 4]) -> [f64; 4] {
        let mut out = [0.0; 4];
        for k in 0..4 {
            out[k] = self.cal(THUMB_SENSORS[k]).angle(thumb[k]);
        }
        out
    }

    /// The profile as TOML text.
    pub fn to_toml(&self) -> String {
        let mut s = format!(
            "format = \"{GLOVE_FORMAT}\"\nname = {}\n",
            toml_str(&self.name)
        );
        for (n, c) in &self.sensors {
            let _ = write!(
                s,
                "\n[sensor.{n}]\ngain = {:?}\noffset = {:?}\n",
                c.gain, c.offset
            );
        }
        s
    }
}

/// A TOML string, by the `toml` crate that reads the file back: it escapes
/// whatever TOML does not allow raw (quotes, backslashes, control characters).
fn toml_str(s: &str) -> String {
    toml::Value::String(s.to_owned()).to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEADER: &str = "object_mm,trial,sample,thumb_rotation,thumb_abduction,thumb_mpj,thumb_ij,index_abduction,index_mpj,index_pij,index_dij";

    /// A profile name with any character TOML can hold (here: every control
    /// character, quotes, backslashes, non-ASCII) is written so that it reads
    /// back the same; a raw carriage return once made the file unreadable.
    #[test]
    fn a_profile_name_with_control_characters_round_trips() {
        let mut p = Profile::bundled().unwrap();
        let mut name: String = (0u32..0x20).filter_map(char::from_u32).collect();
        name.push_str("\u{7f}\u{85} \"quoted\" back\\slash Δd °");
        p.name = name;
        let text = p.to_toml();
        let again = Profile::parse(&text, "again.toml").unwrap();
        assert_eq!(again, p);
    }

    #[test]
    fn parses_and_averages_grasps() {
        let text = format!("# glovemap session v1\n{HEADER}\n10,0,0,131,97,88,102,120,141,133,127\n10,0,1,132,97,88,101,120,141,134,127\n20,0,0,1,2,3,4,5,6,7,8\n");
        let s = Session::parse(&text, "s.csv").unwrap();
        let g = s.grasps();
        assert_eq!(g.len(), 2);
        assert_eq!(g[0].samples, 2);
        assert_eq!(g[0].thumb, [131.5, 97.0, 88.0, 101.5]);
        assert_eq!(g[0].index, [120.0, 141.0, 133.5, 127.0]);
        assert_eq!(g[1].first_line, 5);
        let again = Session::parse(&s.to_csv(), "t.csv").unwrap();
        assert_eq!(again.rows.len(), 3);
        assert_eq!(
            again.grasps(),
            g.iter()
                .cloned()
                .map(|mut x| {
                    x.first_line = if x.object_mm == 10.0 { 3 } else { 5 };
                    x
                })
                .collect::<Vec<_>>()
        );
    }

    fn err(text: &str) -> String {
        Session::parse(text, "s.csv").unwrap_err().to_string()
    }

    #[test]
    fn every_bad_input_names_line_and_column() {
        let e = err(&format!("{HEADER}\n10,0,0,131,97,x,102,120,141,133,127\n"));
        assert!(e.starts_with("s.csv:2: column 6 (`thumb_mpj`)"), "{e}");
        let e = err(&format!(
            "{HEADER}\n10,0,0,131,97,NaN,102,120,141,133,127\n"
        ));
        assert!(e.contains("column 6") && e.contains("finite"), "{e}");
        let e = err(&format!(
            "{HEADER}\n10,0,0,131,97,inf,102,120,141,133,127\n"
        ));
        assert!(e.contains("finite"), "{e}");
        let e = err(&format!(
            "{HEADER}\n10,0,0,131,97,256,102,120,141,133,127\n"
        ));
        assert!(e.contains("outside 0–255"), "{e}");
        let e = err(&format!("{HEADER}\n0,0,0,131,97,25,102,120,141,133,127\n"));
        assert!(
            e.contains("column 1 (`object_mm`)") && e.contains("> 0"),
            "{e}"
        );
        let e = err(&format!("{HEADER}\n"));
        assert!(e.contains("no rows"), "{e}");
        let e = err("object_mm,sample,thumb_rotation\n1,0,3\n");
        assert!(
            e.starts_with("s.csv:1:") && e.contains("thumb_abduction"),
            "{e}"
        );
        let e = err(&format!("{HEADER}\n10,0,0,131\n"));
        assert!(e.starts_with("s.csv:2:") && e.contains("fields"), "{e}");
        let e = err(&format!(
            "{HEADER}\n10,0,0,131,97,25,102,120,141,133,127\n# late\n"
        ));
        assert!(e.starts_with("s.csv:3:"), "{e}");
        let e = err(&format!(
            "{HEADER}\n10,-1,0,131,97,25,102,120,141,133,127\n"
        ));
        assert!(e.contains("(`trial`)"), "{e}");
        let e = err("");
        assert!(e.contains("no header"), "{e}");
    }

    #[test]
    fn extra_sensor_columns_are_carried() {
        let text = format!(
            "object_mm,t_s,middle_mpj,{}\n30,0.05,17,1,2,3,4,5,6,7,8\n",
            SENSORS.join(",")
        );
        let s = Session::parse(&text, "s.csv").unwrap();
        assert!(s.time_in_seconds && !s.has_trial);
        assert_eq!(s.sensors[0], "middle_mpj");
        assert_eq!(s.grasps()[0].thumb, [1.0, 2.0, 3.0, 4.0]);
        assert!(s.to_csv().contains("middle_mpj"));
    }

    #[test]
    fn bundled_profile_loads_and_round_trips() {
        let p = Profile::bundled().unwrap();
        let again = Profile::parse(&p.to_toml(), "x.toml").unwrap();
        assert_eq!(p, again);
    }

    #[test]
    fn profile_missing_a_sensor_is_named() {
        let p = Profile::bundled().unwrap();
        let mut q = p.clone();
        q.sensors.remove("index_pij");
        let e = Profile::parse(&q.to_toml(), "g.toml")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("sensor.index_pij") && e.starts_with("g.toml"),
            "{e}"
        );
        let e = Profile::parse("format = 3", "g.toml")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("g.toml:1:"), "{e}");
    }
}
