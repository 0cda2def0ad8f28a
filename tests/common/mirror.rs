//! A right hand's URDF mirrored in y, as a left hand's is: origins
//! (x, −y, z), rpy (−r, p, −y), axes (−x, y, −z). Shared by the URDF and
//! mesh tests.

/// `urdf` mirrored (see the module).
pub fn mirrored(urdf: &str) -> String {
    fn nums(s: &str) -> Vec<f64> {
        s.split_whitespace().map(|v| v.parse().unwrap()).collect()
    }
    fn fmt(v: &[f64]) -> String {
        v.iter()
            .map(|x| format!("{x}"))
            .collect::<Vec<_>>()
            .join(" ")
    }
    fn attr(tag: &str, name: &str, f: &dyn Fn(Vec<f64>) -> Vec<f64>) -> String {
        let key = format!("{name}=\"");
        let Some(i) = tag.find(&key) else {
            return tag.to_string();
        };
        let start = i + key.len();
        let end = start + tag[start..].find('"').unwrap();
        format!(
            "{}{}{}",
            &tag[..start],
            fmt(&f(nums(&tag[start..end]))),
            &tag[end..]
        )
    }
    let mut out = String::new();
    let mut rest = urdf;
    while let Some(i) = rest.find('<') {
        out.push_str(&rest[..i]);
        let end = i + rest[i..].find('>').unwrap() + 1;
        let tag = &rest[i..end];
        let t = if tag.starts_with("<origin") {
            let t = attr(tag, "xyz", &|v| vec![v[0], -v[1], v[2]]);
            attr(&t, "rpy", &|v| vec![-v[0], v[1], -v[2]])
        } else if tag.starts_with("<axis") {
            attr(tag, "xyz", &|v| vec![-v[0], v[1], -v[2]])
        } else {
            tag.to_string()
        };
        out.push_str(&t);
        rest = &rest[end..];
    }
    out.push_str(rest);
    out
}
