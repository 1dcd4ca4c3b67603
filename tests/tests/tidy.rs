//! House rules that keep the workspace in order (rust-analyzer's "tidy" test): every source
//! file opens with a `//!` module doc, every scenario file in `scenarios/` is valid, and the
//! library crates print nothing (no `dbg!`, `println!` or `eprintln!` outside the binaries).

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    for e in rd.flatten() {
        let p = e.path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

#[test]
fn every_source_file_has_a_module_doc() {
    let mut files = Vec::new();
    for d in ["crates", "xtask", "tests", "benches"] {
        rust_files(&root().join(d), &mut files);
    }
    assert!(files.len() > 20, "found only {} files", files.len());
    let missing: Vec<String> = files
        .iter()
        .filter(|f| {
            let text = std::fs::read_to_string(f).unwrap();
            !text.trim_start().starts_with("//!")
        })
        .map(|f| f.display().to_string())
        .collect();
    assert!(
        missing.is_empty(),
        "files without a `//!` doc: {missing:#?}"
    );
}

#[test]
fn every_scenario_file_is_valid() {
    let dir = root().join("scenarios");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap().flatten() {
        let p = e.path();
        if p.extension().is_some_and(|x| x == "ron") {
            hotfrac_io::scenario::load_scenario(&p).unwrap_or_else(|e| panic!("{e}"));
            n += 1;
        }
    }
    assert!(n >= 11, "expected the 11 lab scenes, found {n}");
}

#[test]
fn library_crates_print_nothing() {
    let mut files = Vec::new();
    for c in [
        "core",
        "neighbors",
        "mechanics",
        "packing",
        "scenario",
        "coupler",
        "io",
    ] {
        rust_files(&root().join("crates").join(c).join("src"), &mut files);
    }
    let mut bad = Vec::new();
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        for (k, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            if ["dbg!(", "println!(", "eprintln!(", "print!("]
                .iter()
                .any(|m| code.contains(m))
            {
                bad.push(format!("{}:{}: {}", f.display(), k + 1, line.trim()));
            }
        }
    }
    assert!(bad.is_empty(), "library code prints: {bad:#?}");
}
