//! Unit meshes: positions and normals (6 floats a vertex) and u32 indices.

use std::f32::consts::TAU;

type Mesh = (Vec<[f32; 6]>, Vec<u32>);

/// A unit sphere of `seg` longitudes and `rings` latitudes.
pub fn sphere(seg: u32, rings: u32) -> Mesh {
    let mut v = Vec::new();
    let mut i = Vec::new();
    for r in 0..=rings {
        let th = std::f32::consts::PI * r as f32 / rings as f32;
        for s in 0..=seg {
            let ph = TAU * s as f32 / seg as f32;
            let p = [th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()];
            v.push([p[0], p[1], p[2], p[0], p[1], p[2]]);
        }
    }
    let w = seg + 1;
    for r in 0..rings {
        for s in 0..seg {
            let a = r * w + s;
            let b = a + w;
            i.extend([a, b, a + 1, a + 1, b, b + 1]);
        }
    }
    (v, i)
}

/// A unit cylinder: radius 1, from z = 0 to z = 1, with caps.
pub fn cylinder(seg: u32) -> Mesh {
    let mut v = Vec::new();
    let mut i = Vec::new();
    for s in 0..=seg {
        let ph = TAU * s as f32 / seg as f32;
        let (x, y) = (ph.cos(), ph.sin());
        v.push([x, y, 0.0, x, y, 0.0]);
        v.push([x, y, 1.0, x, y, 0.0]);
    }
    for s in 0..seg {
        let a = 2 * s;
        i.extend([a, a + 2, a + 1, a + 1, a + 2, a + 3]);
    }
    for (z, nz) in [(0.0f32, -1.0f32), (1.0, 1.0)] {
        let c = v.len() as u32;
        v.push([0.0, 0.0, z, 0.0, 0.0, nz]);
        for s in 0..=seg {
            let ph = TAU * s as f32 / seg as f32;
            v.push([ph.cos(), ph.sin(), z, 0.0, 0.0, nz]);
        }
        for s in 0..seg {
            i.extend([c, c + 1 + s, c + 2 + s]);
        }
    }
    (v, i)
}

/// A unit cone: base circle of radius 1 at z = 0 (capped), apex at z = 1.
pub fn cone(seg: u32) -> Mesh {
    let mut v = Vec::new();
    let mut i = Vec::new();
    let k = 1.0 / 2f32.sqrt();
    for s in 0..=seg {
        let ph = TAU * s as f32 / seg as f32;
        let (x, y) = (ph.cos(), ph.sin());
        v.push([x, y, 0.0, x * k, y * k, k]);
        v.push([0.0, 0.0, 1.0, x * k, y * k, k]);
    }
    for s in 0..seg {
        let a = 2 * s;
        i.extend([a, a + 2, a + 1]);
    }
    let c = v.len() as u32;
    v.push([0.0, 0.0, 0.0, 0.0, 0.0, -1.0]);
    for s in 0..=seg {
        let ph = TAU * s as f32 / seg as f32;
        v.push([ph.cos(), ph.sin(), 0.0, 0.0, 0.0, -1.0]);
    }
    for s in 0..seg {
        i.extend([c, c + 2 + s, c + 1 + s]);
    }
    (v, i)
}

/// A unit cube centred at the origin (side 1), flat normals.
pub fn cube() -> Mesh {
    let mut v = Vec::new();
    let mut i = Vec::new();
    let faces: [([f32; 3], [f32; 3], [f32; 3]); 6] = [
        ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]),
        ([-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]),
        ([0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]),
        ([0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
        ([0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
        ([0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]),
    ];
    for (n, a, b) in faces {
        let base = v.len() as u32;
        for (sa, sb) in [(-0.5f32, -0.5f32), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)] {
            let p: [f32; 3] = std::array::from_fn(|k| n[k] * 0.5 + a[k] * sa + b[k] * sb);
            v.push([p[0], p[1], p[2], n[0], n[1], n[2]]);
        }
        i.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
    }
    (v, i)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indices_in_range_and_normals_unit() {
        for (v, i) in [sphere(8, 6), cylinder(8), cone(8), cube()] {
            assert!(i.iter().all(|&k| (k as usize) < v.len()));
            assert_eq!(i.len() % 3, 0);
            for p in &v {
                let n = (p[3] * p[3] + p[4] * p[4] + p[5] * p[5]).sqrt();
                assert!((n - 1.0).abs() < 1e-5);
            }
        }
    }
}
