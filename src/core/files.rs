//! File plumbing shared by every reader and writer: positions in text, TOML
//! syntax errors as (line, column, message), whole-or-nothing writes.

use std::path::Path;

/// 1-based line and column of a byte offset.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let column = before.rfind('\n').map_or(offset, |p| offset - p - 1) + 1;
    (line, column)
}

/// Where a TOML error is (1-based line, column) and what it says.
pub fn toml_position(text: &str, e: &toml::de::Error) -> (usize, usize, String) {
    let (line, column) = e.span().map(|s| line_col(text, s.start)).unwrap_or((1, 1));
    (line, column, e.message().to_string())
}

/// Reads a whole text file; returns the path as text (for error messages) too.
/// A byte-order mark is dropped; bytes that are not UTF-8 are an error that
/// names their line and column.
pub fn read_text(path: &Path) -> Result<(String, String), (String, std::io::Error)> {
    let file = path.display().to_string();
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) => return Err((file, e)),
    };
    match String::from_utf8(bytes) {
        Ok(mut text) => {
            if text.starts_with('\u{feff}') {
                text.drain(..'\u{feff}'.len_utf8());
            }
            Ok((text, file))
        }
        Err(e) => {
            let good = e.utf8_error().valid_up_to();
            let before = &e.as_bytes()[..good];
            let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
            let column = good
                - before
                    .iter()
                    .rposition(|&b| b == b'\n')
                    .map_or(0, |p| p + 1)
                + 1;
            Err((
                file,
                std::io::Error::new(
                    std::io::ErrorKind::InvalidData,
                    format!(
                        "line {line}, column {column}: not UTF-8 text (byte 0x{:02x})",
                        e.as_bytes()[good]
                    ),
                ),
            ))
        }
    }
}

/// A file that could not be written.
#[derive(Debug, thiserror::Error)]
#[error("{file}: cannot write: {source}")]
pub struct WriteError {
    /// The file.
    pub file: String,
    /// The OS error.
    pub source: std::io::Error,
}

/// Creates an output directory (one level: its parent must exist, so that a
/// mistyped path fails instead of growing a tree); an existing directory is
/// fine.
pub fn output_dir(dir: &Path) -> Result<(), WriteError> {
    let err = |source| WriteError {
        file: dir.display().to_string(),
        source,
    };
    if dir.is_dir() {
        return Ok(());
    }
    if let Some(parent) = dir.parent().filter(|d| !d.as_os_str().is_empty()) {
        if !parent.is_dir() {
            return Err(err(std::io::Error::new(
                std::io::ErrorKind::NotFound,
                format!("directory {} does not exist", parent.display()),
            )));
        }
    }
    std::fs::create_dir(dir).map_err(err)
}

/// Writes a file whole or not at all: a temporary file beside it, then a rename.
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<(), WriteError> {
    let (target, tmp) = target_of(path)?;
    let io = |source| WriteError {
        file: path.display().to_string(),
        source,
    };
    std::fs::write(&tmp, contents).map_err(io)?;
    std::fs::rename(&tmp, &target).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io(e)
    })
}

/// Checks, before a long job (a recording, a stream, a study), that
/// [`write_atomic`] will be able to write `path` at its end: the directory
/// exists and takes a new file, and the path is not a directory or another
/// file that is not a regular one. Leaves nothing behind.
pub fn check_writable(path: &Path) -> Result<(), WriteError> {
    let (_, tmp) = target_of(path)?;
    probe(&tmp).map_err(|source| WriteError {
        file: path.display().to_string(),
        source,
    })
}

/// Checks, before a long job, that [`output_dir`] will be able to make (or
/// use) `dir` at its end: an existing directory must take a new file; a new
/// one needs its parent. Creates nothing.
pub fn check_output_dir(dir: &Path) -> Result<(), WriteError> {
    let err = |source| WriteError {
        file: dir.display().to_string(),
        source,
    };
    if dir.is_dir() {
        return probe(&dir.join(format!(".glovemap-probe{}", std::process::id()))).map_err(err);
    }
    if dir.exists() {
        return Err(err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "exists and is not a directory",
        )));
    }
    match dir.parent().filter(|d| !d.as_os_str().is_empty()) {
        Some(parent) if !parent.is_dir() => Err(err(std::io::Error::new(
            std::io::ErrorKind::NotFound,
            format!("directory {} does not exist", parent.display()),
        ))),
        _ => Ok(()),
    }
}

/// Creates `tmp` as a new file and removes it again.
fn probe(tmp: &Path) -> std::io::Result<()> {
    std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(tmp)?;
    std::fs::remove_file(tmp)
}

/// The file [`write_atomic`] replaces for `path` (a symlink's target) and the
/// temporary file beside it, once the path is known to be writable there.
fn target_of(path: &Path) -> Result<(std::path::PathBuf, std::path::PathBuf), WriteError> {
    let io = |source| WriteError {
        file: path.display().to_string(),
        source,
    };
    // The directory must exist: a typo in an output path is an error, not a
    // new tree of directories.
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        if !dir.is_dir() {
            return Err(io(std::io::Error::new(
                std::io::ErrorKind::NotFound,
                format!("directory {} does not exist", dir.display()),
            )));
        }
    }
    // A symlink is followed (the file it names is replaced, the link kept);
    // anything that exists and is not a regular file (a directory, a device
    // node, a pipe) is refused rather than renamed over.
    let target = match std::fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_symlink() => match std::fs::canonicalize(path) {
            Ok(t) => t,
            // A link to a file not made yet: the file it names, beside the
            // link when the name is relative.
            Err(_) => {
                let to = std::fs::read_link(path).map_err(io)?;
                match path.parent() {
                    Some(dir) if to.is_relative() => dir.join(to),
                    _ => to,
                }
            }
        },
        _ => path.to_path_buf(),
    };
    if let Ok(m) = std::fs::metadata(&target) {
        if !m.is_file() {
            return Err(io(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                "exists and is not a regular file; give a file path",
            )));
        }
    }
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    let tmp = target.with_file_name(format!(".{name}.tmp{}", std::process::id()));
    Ok((target, tmp))
}
