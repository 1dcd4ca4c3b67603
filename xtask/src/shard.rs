//! Sharding the suite: `--shard K/N` and `--report`.
//!
//! The unit of work is one check id. The plan is the list of ids the unsharded run would run
//! with the same `--quick` / `--only` (in suite order); shard K runs the ids whose index in the
//! plan satisfies `index % N == K − 1`. A shard runs its ids in one child process of this
//! program (`reproduce-figures --only … --mark-checks`, so the scenes its checks share are run
//! once) and splits the child's output at the `::check ID` markers into each check's lines
//! (its scene lines and its PASS/FAIL lines), which it writes to `OUT/shard-K-of-N.json`.
//! `--report` reads every shard file of `OUT`, refuses if one is missing or if they do not
//! belong to one plan, and prints every check's lines in suite order with the suite's last
//! line. Checks that share a scene but land in different shards each run it (the cost of the
//! split; the results are the same, every run being deterministic).

use anyhow::{bail, Context, Result};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

/// The marker line a child prints before each check (with `--mark-checks`).
pub const CHECK_MARKER: &str = "::check ";
/// The marker line a child prints after its last check.
pub const END_MARKER: &str = "::end";

/// The ids of `plan` that shard `index` of `count` runs (1-based `index`).
pub fn shard_ids(plan: &[String], index: usize, count: usize) -> Vec<String> {
    plan.iter()
        .enumerate()
        .filter(|(k, _)| k % count == index - 1)
        .map(|(_, id)| id.clone())
        .collect()
}

/// Split a child's output at the markers into `(id, lines)`; lines before the first marker
/// and from the end marker on are dropped.
pub fn split_marked(lines: &[String]) -> Vec<(String, Vec<String>)> {
    let mut out: Vec<(String, Vec<String>)> = Vec::new();
    let mut open = false;
    for l in lines {
        if let Some(id) = l.strip_prefix(CHECK_MARKER) {
            out.push((id.trim().to_string(), Vec::new()));
            open = true;
        } else if l.trim() == END_MARKER {
            open = false;
        } else if open {
            if let Some(last) = out.last_mut() {
                last.1.push(l.clone());
            }
        }
    }
    out
}

/// One shard's results.
#[derive(Clone, Debug, PartialEq)]
pub struct ShardResult {
    /// 1-based shard number.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
    /// Reduced specimens (`--quick`).
    pub quick: bool,
    /// The whole plan (every shard's ids, in suite order).
    pub plan: Vec<String>,
    /// The lines of each check this shard ran.
    pub checks: Vec<(String, Vec<String>)>,
    /// Whether the child ran to its end with every check passing.
    pub ok: bool,
}

impl ShardResult {
    /// The shard file name: `shard-K-of-N.json`.
    pub fn file_name(index: usize, count: usize) -> String {
        format!("shard-{index}-of-{count}.json")
    }

    /// As JSON.
    pub fn to_json(&self) -> Value {
        json!({
            "shard": self.index,
            "count": self.count,
            "quick": self.quick,
            "plan": self.plan,
            "ok": self.ok,
            "checks": self.checks.iter().map(|(id, lines)| json!({"id": id, "lines": lines})).collect::<Vec<_>>(),
        })
    }

    /// From JSON written by [`ShardResult::to_json`]; `path` for messages.
    pub fn from_json(v: &Value, path: &Path) -> Result<Self> {
        let bad = || anyhow::anyhow!("{} is not a shard file of this suite", path.display());
        let strings = |v: &Value| -> Result<Vec<String>> {
            v.as_array()
                .ok_or_else(bad)?
                .iter()
                .map(|s| s.as_str().map(str::to_string).ok_or_else(bad))
                .collect()
        };
        let mut checks = Vec::new();
        for c in v["checks"].as_array().ok_or_else(bad)? {
            let id = c["id"].as_str().ok_or_else(bad)?.to_string();
            checks.push((id, strings(&c["lines"])?));
        }
        Ok(Self {
            index: v["shard"].as_u64().ok_or_else(bad)? as usize,
            count: v["count"].as_u64().ok_or_else(bad)? as usize,
            quick: v["quick"].as_bool().ok_or_else(bad)?,
            plan: strings(&v["plan"])?,
            checks,
            ok: v["ok"].as_bool().ok_or_else(bad)?,
        })
    }
}

/// Merge every shard's results: refuses a missing shard, shards of different counts, modes or
/// plans, and a planned check no shard reported. Returns the lines in plan order and whether
/// the merged suite passed (every shard ok and no `FAIL` line).
pub fn merge(mut shards: Vec<ShardResult>) -> Result<(Vec<String>, bool)> {
    let Some(first) = shards.first().cloned() else {
        bail!("no shard files (shard-K-of-N.json) found; run the shards first");
    };
    if let Some(s) = shards.iter().find(|s| s.count != first.count) {
        bail!(
            "shard files of different splits ({} and {} shards); remove the stale ones",
            first.count,
            s.count
        );
    }
    shards.sort_by_key(|s| s.index);
    shards.dedup_by_key(|s| s.index);
    let missing: Vec<String> = (1..=first.count)
        .filter(|k| !shards.iter().any(|s| s.index == *k))
        .map(|k| ShardResult::file_name(k, first.count))
        .collect();
    if !missing.is_empty() {
        bail!(
            "{} of {} shard file(s) missing: {}",
            missing.len(),
            first.count,
            missing.join(", ")
        );
    }
    if let Some(s) = shards
        .iter()
        .find(|s| s.plan != first.plan || s.quick != first.quick)
    {
        bail!(
            "shard {} of {} ran another plan or mode than shard {}; run every shard with the same flags",
            s.index,
            s.count,
            first.index
        );
    }
    let mut lines = Vec::new();
    let mut ok = shards.iter().all(|s| s.ok);
    for id in &first.plan {
        let Some((_, l)) = shards
            .iter()
            .flat_map(|s| s.checks.iter())
            .find(|(c, _)| c == id)
        else {
            bail!("no shard reported check `{id}` (a shard ended early); re-run its shard");
        };
        ok &= !l.iter().any(|x| x.starts_with("FAIL "));
        lines.extend(l.iter().cloned());
    }
    Ok((lines, ok))
}

/// Run shard `index` of `count` of `plan` in a child process and write its shard file into
/// `out`; the child's output is passed through as it comes. Returns whether it passed.
pub fn run_shard(
    plan: &[String],
    index: usize,
    count: usize,
    quick: bool,
    out: &Path,
) -> Result<bool> {
    use std::io::BufRead;
    let ids = shard_ids(plan, index, count);
    let mut lines = Vec::new();
    let mut ok = true;
    if !ids.is_empty() {
        let exe = std::env::current_exe().context("finding the xtask program")?;
        let mut cmd = std::process::Command::new(exe);
        cmd.arg("reproduce-figures")
            .arg("--out")
            .arg(out)
            .arg("--mark-checks");
        if quick {
            cmd.arg("--quick");
        }
        for id in &ids {
            cmd.arg("--only").arg(id);
        }
        let mut child = cmd
            .stdout(std::process::Stdio::piped())
            .spawn()
            .context("starting the shard's suite")?;
        let stdout = child.stdout.take().context("the child's output")?;
        for l in std::io::BufReader::new(stdout).lines() {
            let l = l?;
            if !l.starts_with(CHECK_MARKER) && l.trim() != END_MARKER {
                println!("{l}");
            }
            lines.push(l);
        }
        let status = child.wait()?;
        ok = status.success();
    }
    let checks = split_marked(&lines);
    for id in &ids {
        if !checks.iter().any(|(c, _)| c == id) {
            ok = false;
        }
    }
    let r = ShardResult {
        index,
        count,
        quick,
        plan: plan.to_vec(),
        checks,
        ok,
    };
    let path = out.join(ShardResult::file_name(index, count));
    let text = serde_json::to_string_pretty(&r.to_json())?;
    hotfrac_io::write_atomic(&path, text.as_bytes())?;
    println!(
        "shard {index}/{count}: {} check(s) ({}); results in {}",
        ids.len(),
        ids.join(", "),
        path.display()
    );
    Ok(ok)
}

/// Read every `shard-K-of-N.json` of `out` and merge them (see [`merge`]).
pub fn report(out: &Path) -> Result<(Vec<String>, bool, usize, bool)> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(out)
        .with_context(|| format!("reading {}", out.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with("shard-") && n.ends_with(".json"))
        })
        .collect();
    files.sort();
    let mut shards = Vec::new();
    for f in &files {
        let text =
            std::fs::read_to_string(f).with_context(|| format!("reading {}", f.display()))?;
        let v: Value =
            serde_json::from_str(&text).with_context(|| format!("reading {}", f.display()))?;
        shards.push(ShardResult::from_json(&v, f)?);
    }
    let count = shards.first().map_or(0, |s| s.count);
    let quick = shards.first().is_some_and(|s| s.quick);
    let (lines, ok) = merge(shards)?;
    Ok((lines, ok, count, quick))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan() -> Vec<String> {
        ["a", "b", "c", "d", "e"].map(String::from).to_vec()
    }

    #[test]
    fn the_shards_split_the_plan_once_each() {
        assert_eq!(shard_ids(&plan(), 1, 2), ["a", "c", "e"]);
        assert_eq!(shard_ids(&plan(), 2, 2), ["b", "d"]);
        for n in 1..=6 {
            let mut all: Vec<String> = (1..=n).flat_map(|k| shard_ids(&plan(), k, n)).collect();
            all.sort();
            assert_eq!(all, plan(), "{n} shards");
        }
        assert!(shard_ids(&plan(), 6, 6).is_empty());
    }

    fn shard(index: usize, count: usize, ids: &[&str]) -> ShardResult {
        ShardResult {
            index,
            count,
            quick: true,
            plan: plan(),
            checks: ids
                .iter()
                .map(|id| {
                    (
                        id.to_string(),
                        vec![format!("scene {id}-run"), format!("PASS {id}: measured 1")],
                    )
                })
                .collect(),
            ok: true,
        }
    }

    #[test]
    fn markers_split_a_childs_output_into_checks() {
        let out: Vec<String> = [
            "noise",
            "::check a",
            "scene x",
            "PASS a: ok",
            "::check c",
            "FAIL c: bad",
            "::end",
            "suite had failures",
        ]
        .map(String::from)
        .to_vec();
        let s = split_marked(&out);
        assert_eq!(
            s,
            vec![
                (
                    "a".to_string(),
                    vec!["scene x".to_string(), "PASS a: ok".to_string()]
                ),
                ("c".to_string(), vec!["FAIL c: bad".to_string()]),
            ]
        );
    }

    #[test]
    fn merge_prints_suite_order_and_refuses_missing_or_mixed_shards() {
        let a = shard(1, 2, &["a", "c", "e"]);
        let b = shard(2, 2, &["b", "d"]);
        // Order of the files does not matter; the lines come in plan order.
        let (lines, ok) = merge(vec![b.clone(), a.clone()]).unwrap();
        assert!(ok);
        let ids: Vec<&str> = lines
            .iter()
            .filter_map(|l| l.strip_prefix("PASS "))
            .map(|l| &l[..1])
            .collect();
        assert_eq!(ids, ["a", "b", "c", "d", "e"]);
        // Round trip through the file format.
        let back = ShardResult::from_json(&a.to_json(), Path::new("s.json")).unwrap();
        assert_eq!(back, a);

        let e = merge(vec![a.clone()]).unwrap_err().to_string();
        assert!(e.contains("shard-2-of-2.json"), "{e}");
        let e = merge(vec![a.clone(), shard(2, 3, &["b"])])
            .unwrap_err()
            .to_string();
        assert!(e.contains("different splits"), "{e}");
        let e = merge(vec![a.clone(), shard(2, 2, &["b"])])
            .unwrap_err()
            .to_string();
        assert!(e.contains("`d`"), "{e}");
        assert!(merge(vec![]).is_err());

        let mut failing = b.clone();
        failing.checks[1]
            .1
            .push("FAIL balance-d: energy".to_string());
        let (_, ok) = merge(vec![a.clone(), failing]).unwrap();
        assert!(!ok, "a FAIL line fails the merged suite");
        let mut crashed = b;
        crashed.ok = false;
        assert!(!merge(vec![a, crashed]).unwrap().1);
    }
}
