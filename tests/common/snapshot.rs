//! Golden-image comparison with a tolerance: a pixel fails when any channel
//! differs by more than `threshold`; an image fails when more than
//! `max_failing` of its pixels fail. Rasterizers differ by a rounding here and
//! there (llvmpipe through GL or Vulkan, a laptop GPU), never by a shape.
//!
//! Update the goldens with `GLOVEMAP_UPDATE_SNAPSHOTS=1 cargo test --release`:
//! every compared image is then written as the new golden. On a failure the
//! new image and a difference image are written beside the golden
//! (`NAME.new.png`, `NAME.diff.png`; both are git-ignored).

use std::path::{Path, PathBuf};

use glovemap::scene::raster::Canvas;

/// Tolerances of a comparison.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerance {
    /// Largest per-channel difference of a matching pixel, 0–255.
    pub threshold: u8,
    /// Largest share of failing pixels, 0–1.
    pub max_failing: f64,
}

impl Default for Tolerance {
    fn default() -> Tolerance {
        Tolerance {
            threshold: 48,
            max_failing: 0.005,
        }
    }
}

/// What a comparison found.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// Pixels over the threshold.
    pub failing: usize,
    /// All pixels.
    pub total: usize,
    /// Largest channel difference seen.
    pub max_diff: u8,
}

/// Decodes a PNG (8-bit RGB or RGBA) into a canvas.
pub fn read_png(path: &Path) -> Result<Canvas, String> {
    let file = std::fs::File::open(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let decoder = png::Decoder::new(std::io::BufReader::new(file));
    let mut reader = decoder
        .read_info()
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| format!("{}: image too large", path.display()))?;
    let mut buf = vec![0; size];
    let info = reader
        .next_frame(&mut buf)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let (w, h) = (info.width as usize, info.height as usize);
    let pixels = match (info.color_type, info.bit_depth) {
        (png::ColorType::Rgba, png::BitDepth::Eight) => buf[..w * h * 4].to_vec(),
        (png::ColorType::Rgb, png::BitDepth::Eight) => buf[..w * h * 3]
            .chunks(3)
            .flat_map(|c| [c[0], c[1], c[2], 255])
            .collect(),
        other => return Err(format!("{}: unsupported PNG {other:?}", path.display())),
    };
    Ok(Canvas {
        width: w,
        height: h,
        pixels,
    })
}

/// Compares two images of the same size; also returns a difference image.
pub fn compare(a: &Canvas, b: &Canvas, t: Tolerance) -> (Comparison, Canvas) {
    let mut diff = Canvas::new(a.width, a.height);
    let mut failing = 0;
    let mut max_diff = 0;
    for i in 0..a.width * a.height {
        let d = (0..3)
            .map(|k| a.pixels[i * 4 + k].abs_diff(b.pixels[i * 4 + k]))
            .max()
            .unwrap_or(0);
        max_diff = max_diff.max(d);
        let px = &mut diff.pixels[i * 4..i * 4 + 4];
        if d > t.threshold {
            failing += 1;
            px.copy_from_slice(&[230, 0, 0, 255]);
        } else {
            let g =
                255 - (a.pixels[i * 4] / 4 + a.pixels[i * 4 + 1] / 4 + a.pixels[i * 4 + 2] / 4) / 3;
            let g = 255 - (255 - g) / 3;
            px.copy_from_slice(&[g, g, g, 255]);
        }
    }
    (
        Comparison {
            failing,
            total: a.width * a.height,
            max_diff,
        },
        diff,
    )
}

fn sibling(golden: &Path, suffix: &str) -> PathBuf {
    let stem = golden
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_default();
    golden.with_file_name(format!("{stem}.{suffix}.png"))
}

/// Checks `image` against the golden at `golden` (writes it when
/// `GLOVEMAP_UPDATE_SNAPSHOTS` is set, or when there is none yet and
/// `GLOVEMAP_UPDATE_SNAPSHOTS=missing`).
pub fn check(image: &Canvas, golden: &Path, t: Tolerance) -> Result<Comparison, String> {
    let update = std::env::var("GLOVEMAP_UPDATE_SNAPSHOTS").ok();
    let write = |p: &Path, c: &Canvas| {
        let png = c.to_png().map_err(|e| e.to_string())?;
        glovemap::files::write_atomic(p, &png).map_err(|e| e.to_string())
    };
    if update.as_deref().is_some_and(|v| v != "missing") || (update.is_some() && !golden.exists()) {
        write(golden, image)?;
        return Ok(Comparison {
            failing: 0,
            total: image.width * image.height,
            max_diff: 0,
        });
    }
    let want = read_png(golden).map_err(|e| {
        format!("{e}\n(no golden yet? run GLOVEMAP_UPDATE_SNAPSHOTS=1 cargo test --release and commit tests/snapshots/)")
    })?;
    if (want.width, want.height) != (image.width, image.height) {
        write(&sibling(golden, "new"), image)?;
        return Err(format!(
            "{}: golden is {}x{}, image is {}x{}",
            golden.display(),
            want.width,
            want.height,
            image.width,
            image.height
        ));
    }
    let (c, diff) = compare(image, &want, t);
    if c.failing as f64 > t.max_failing * c.total as f64 {
        write(&sibling(golden, "new"), image)?;
        write(&sibling(golden, "diff"), &diff)?;
        return Err(format!(
            "{}: {} of {} pixels ({:.2}%) differ by more than {} (largest {}); allowed {:.2}%. Wrote {} and {}",
            golden.display(),
            c.failing,
            c.total,
            100.0 * c.failing as f64 / c.total as f64,
            t.threshold,
            c.max_diff,
            100.0 * t.max_failing,
            sibling(golden, "new").display(),
            sibling(golden, "diff").display()
        ));
    }
    Ok(c)
}
