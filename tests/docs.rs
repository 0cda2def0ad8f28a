#![allow(clippy::unwrap_used)]
//! The specifications the code cites live in the repository (docs/), and are
//! the same as the shared originals when those are beside the repository.

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            files(&p, out);
        } else if p
            .extension()
            .is_some_and(|x| x == "rs" || x == "md" || x == "toml")
        {
            out.push(p);
        }
    }
}

#[test]
fn every_cited_spec_is_in_docs() {
    let mut all = Vec::new();
    for d in ["src", "tests", "assets"] {
        files(&root().join(d), &mut all);
    }
    all.push(root().join("README.md"));
    all.push(root().join("ARCHITECTURE.md"));
    let mut cited = std::collections::BTreeSet::new();
    for f in &all {
        let text = std::fs::read_to_string(f).unwrap();
        for (i, _) in text.match_indices("docs/") {
            let name: String = text[i + 5..]
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '.' || *c == '_')
                .collect();
            if let Some(name) = name.strip_suffix('.').map_or(Some(name.as_str()), Some) {
                if name.ends_with(".md") {
                    cited.insert(name.to_string());
                }
            }
        }
    }
    for name in ["MODEL.md", "FORMATS.md", "HARDWARE.md"] {
        assert!(cited.contains(name), "nothing cites docs/{name}");
    }
    for name in &cited {
        assert!(
            root().join("docs").join(name).is_file(),
            "docs/{name} is cited but not in the repository"
        );
    }
    // No citation points outside the repository.
    for f in &all {
        if f.ends_with("tests/docs.rs") || f.starts_with(root().join("tests/data")) {
            continue;
        }
        let text = std::fs::read_to_string(f).unwrap();
        assert!(
            !text.contains("../shared/spec"),
            "{} cites ../shared/spec, which a clone does not have",
            f.display()
        );
    }
}

#[test]
fn the_copies_match_the_shared_originals() {
    let shared = root().join("../shared/spec");
    if !shared.is_dir() {
        eprintln!("no ../shared/spec beside the repository: nothing to compare");
        return;
    }
    for name in ["MODEL.md", "FORMATS.md", "HARDWARE.md"] {
        let ours = std::fs::read_to_string(root().join("docs").join(name)).unwrap();
        let theirs = std::fs::read_to_string(shared.join(name)).unwrap();
        assert!(
            ours == theirs,
            "docs/{name} differs from ../shared/spec/{name}: copy it again"
        );
    }
}
