//! Issue 11 item 5: the figure suite split into two shards, run one after the other and merged
//! with `--report`, prints the same PASS/FAIL lines, in the same order, as one unsharded run of
//! the same checks (the two cheapest of the quick plan: `perm` and `pressurise`, one per shard).

use std::path::Path;
use std::process::Command;

/// Run the suite's binary with `args`; its stdout, and whether it exited with success.
fn xtask(args: &[&str], out: &Path) -> (String, bool) {
    let o = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .arg("reproduce-figures")
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .expect("the suite runs");
    (
        String::from_utf8(o.stdout).expect("UTF-8"),
        o.status.success(),
    )
}

/// The verdict lines: every `PASS …` / `FAIL …` line (with its measured values), in order.
fn verdicts(stdout: &str) -> Vec<&str> {
    stdout
        .lines()
        .filter(|l| l.starts_with("PASS ") || l.starts_with("FAIL "))
        .collect()
}

#[test]
fn two_merged_shards_print_the_pass_fail_lines_of_one_unsharded_run() {
    let root = std::env::temp_dir().join(format!("hotfrac-xtask-shards-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let checks = ["--quick", "--only", "perm", "--only", "pressurise"];

    let whole = root.join("whole");
    let (one, one_ok) = xtask(&[&checks[..], &["--jobs", "1"]].concat(), &whole);
    let expected = verdicts(&one);
    assert_eq!(expected.len(), 2, "one verdict per check:\n{one}");
    assert!(expected[0].contains(" perm:") && expected[1].contains(" pressurise:"));

    let split = root.join("split");
    for k in ["1/2", "2/2"] {
        let (text, _) = xtask(&[&checks[..], &["--shard", k]].concat(), &split);
        assert!(
            split.join(format!("shard-{}-of-2.json", &k[..1])).is_file(),
            "shard {k} wrote no file:\n{text}"
        );
    }
    let (merged, merged_ok) = xtask(&["--report"], &split);
    assert_eq!(verdicts(&merged), expected, "merged report:\n{merged}");
    assert_eq!(merged_ok, one_ok, "the same exit status");
    let last = if one_ok {
        "suite passed"
    } else {
        "suite had failures"
    };
    assert!(merged.lines().any(|l| l.starts_with(last)), "{merged}");

    // A report with a shard missing is refused, naming it.
    std::fs::remove_file(split.join("shard-2-of-2.json")).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(["reproduce-figures", "--report", "--out"])
        .arg(&split)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("missing") && err.contains("shard-2-of-2.json"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&root);
}
