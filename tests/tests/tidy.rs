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

/// The modules of one crate's `src` and the modules each names through `crate::…` (the crate
/// root, which declares them, excluded; a file's `#[cfg(test)]` module excluded).
fn module_graph(src: &Path) -> Vec<(String, Vec<String>)> {
    let mut files = Vec::new();
    rust_files(src, &mut files);
    let name = |f: &Path| -> String {
        let rel = f.strip_prefix(src).unwrap().with_extension("");
        let parts: Vec<String> = rel
            .components()
            .map(|c| c.as_os_str().to_string_lossy().into_owned())
            .filter(|c| c != "mod")
            .collect();
        parts.join("::")
    };
    let mods: Vec<String> = files.iter().map(|f| name(f)).collect();
    let mut out = Vec::new();
    for f in &files {
        let me = name(f);
        if me == "lib" || me == "main" {
            continue;
        }
        let text = std::fs::read_to_string(f).unwrap();
        let code = text.split("#[cfg(test)]\nmod tests").next().unwrap_or("");
        let mut deps = Vec::new();
        for (k, _) in code.match_indices("crate::") {
            let rest = &code[k + "crate::".len()..];
            let path: String = rest
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == ':')
                .collect();
            let segs: Vec<&str> = path.split("::").filter(|s| !s.is_empty()).collect();
            // The longest prefix of the path that names a module file.
            let target = (1..=segs.len())
                .rev()
                .map(|n| segs[..n].join("::"))
                .find(|m| mods.contains(m));
            if let Some(t) = target {
                if t != me && !me.starts_with(&format!("{t}::")) && !deps.contains(&t) {
                    deps.push(t);
                }
            }
        }
        out.push((me, deps));
    }
    out
}

#[test]
fn no_crate_has_an_import_cycle_between_its_files() {
    let mut srcs: Vec<PathBuf> = std::fs::read_dir(root().join("crates"))
        .unwrap()
        .flatten()
        .map(|e| e.path().join("src"))
        .filter(|p| p.is_dir())
        .collect();
    srcs.push(root().join("xtask").join("src"));
    srcs.sort();
    let mut cycles = Vec::new();
    for src in &srcs {
        let g = module_graph(src);
        let deps = |m: &str| -> Vec<String> {
            g.iter()
                .find(|(n, _)| n == m)
                .map(|(_, d)| d.clone())
                .unwrap_or_default()
        };
        // A module that reaches itself again: depth-first from each module.
        for (start, _) in &g {
            let mut stack = vec![(start.clone(), vec![start.clone()])];
            let mut seen = Vec::new();
            while let Some((m, path)) = stack.pop() {
                for d in deps(&m) {
                    if &d == start {
                        let mut p = path.clone();
                        p.push(d.clone());
                        cycles.push(format!("{}: {}", src.display(), p.join(" → ")));
                    } else if !seen.contains(&d) {
                        seen.push(d.clone());
                        let mut p = path.clone();
                        p.push(d.clone());
                        stack.push((d, p));
                    }
                }
            }
        }
    }
    assert!(
        cycles.is_empty(),
        "import cycles between files: {cycles:#?}"
    );
}
