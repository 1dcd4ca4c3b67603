//! Fuzzing of scenario text (issue 11 item 3): a seeded corpus of mutations of
//! `scenarios/*.ron` (numbers replaced by extremes, subnormals, negatives and NaN-like text;
//! lines deleted or duplicated; fields renamed; truncation; bracket damage; bytes that are not
//! UTF-8). Each case is parsed and validated as `hotfrac check` does, and the derived
//! quantities of `check` are computed for the accepted ones, in a thread with a time limit.
//! Shown: no panic, no hang, every rejection names line:column or the field, and a file that is
//! not UTF-8 says so with the byte offset. The corpus counts are printed
//! (`cargo test --release -p hotfrac-tests --test fuzz_scenarios -- --nocapture`).

use hotfrac_io::scenario::{parse_scenario_bytes, ScenarioError};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// Mutations per scenario file.
const PER_FILE: usize = 30;
/// Time limit of one case (parse, validate and, if accepted, the derived quantities).
const LIMIT: Duration = Duration::from_secs(10);

/// SplitMix64: a small, seeded, reproducible generator (no dependency).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

const EXTREMES: [&str; 24] = [
    "1e308",
    "1e-320",
    "4.9e-324",
    "-1e300",
    "0",
    "0.0",
    "-0.0",
    "1e26",
    "-5",
    "NaN",
    "inf",
    "-inf",
    "1e9999",
    "1e",
    "--1",
    ".",
    "1..2",
    "18446744073709551616",
    "-18446744073709551617",
    "0x1p3",
    "1_000",
    "2.2250738585072014e-308",
    "1.8e19",
    "nan(0)",
];

/// Byte ranges of number literals (outside identifiers).
fn numbers(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut k = 0;
    while k < b.len() {
        let prev_ok = k == 0 || !(b[k - 1].is_ascii_alphanumeric() || b"_.".contains(&b[k - 1]));
        let starts =
            b[k].is_ascii_digit() || (b[k] == b'-' && k + 1 < b.len() && b[k + 1].is_ascii_digit());
        if prev_ok && starts {
            let s = k;
            k += 1;
            while k < b.len() && (b[k].is_ascii_digit() || b".eE+-_".contains(&b[k])) {
                k += 1;
            }
            out.push((s, k));
        } else {
            k += 1;
        }
    }
    out
}

/// Byte ranges of identifiers followed by `:` (field names).
fn field_names(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut k = 0;
    while k < b.len() {
        if b[k].is_ascii_alphabetic() && (k == 0 || !(b[k - 1].is_ascii_alphanumeric())) {
            let s = k;
            while k < b.len() && (b[k].is_ascii_alphanumeric() || b[k] == b'_') {
                k += 1;
            }
            if b.get(k) == Some(&b':') {
                out.push((s, k));
            }
        } else {
            k += 1;
        }
    }
    out
}

/// One mutation of `text`: (kind, bytes).
fn mutate(text: &str, rng: &mut Rng) -> (&'static str, Vec<u8>) {
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    match rng.below(9) {
        0 | 1 => {
            let nums = numbers(text);
            let (s, e) = nums[rng.below(nums.len())];
            let with = EXTREMES[rng.below(EXTREMES.len())];
            let out = format!("{}{with}{}", &text[..s], &text[e..]);
            ("number", out.into_bytes())
        }
        2 => {
            let k = rng.below(lines.len());
            let out: String = lines
                .iter()
                .enumerate()
                .filter(|(i, _)| *i != k)
                .map(|(_, l)| *l)
                .collect();
            ("delete_line", out.into_bytes())
        }
        3 => {
            let k = rng.below(lines.len());
            let mut out = String::new();
            for (i, l) in lines.iter().enumerate() {
                out.push_str(l);
                if i == k {
                    out.push_str(l);
                }
            }
            ("duplicate_line", out.into_bytes())
        }
        4 => {
            let names = field_names(text);
            let (s, e) = names[rng.below(names.len())];
            let name = &text[s..e];
            let renamed = match rng.below(3) {
                0 => format!("{name}x"),
                1 => name.chars().rev().collect(),
                _ => name.replacen('_', "", 1) + "_",
            };
            let out = format!("{}{renamed}{}", &text[..s], &text[e..]);
            ("rename_field", out.into_bytes())
        }
        5 => {
            let mut cut = rng.below(text.len());
            while !text.is_char_boundary(cut) {
                cut -= 1;
            }
            ("truncate", text.as_bytes()[..cut].to_vec())
        }
        6 => {
            let brackets: Vec<usize> = text
                .char_indices()
                .filter(|(_, c)| "(),[]".contains(*c))
                .map(|(i, _)| i)
                .collect();
            let at = brackets[rng.below(brackets.len())];
            let mut out = text.to_string();
            if rng.below(2) == 0 {
                out.remove(at);
            } else {
                let c = ['(', ')', ',', '[', ']'][rng.below(5)];
                out.insert(at, c);
            }
            ("bracket", out.into_bytes())
        }
        7 => {
            let mut bytes = text.as_bytes().to_vec();
            let mut at = rng.below(bytes.len());
            while !text.is_char_boundary(at) {
                at -= 1;
            }
            let bad: &[u8] =
                [&[0xff][..], &[0xc3][..], &[0xe2, 0x82][..], &[0x80][..]][rng.below(4)];
            bytes.splice(at..at, bad.iter().copied());
            ("non_utf8", bytes)
        }
        _ => {
            // Two mutations on top of each other.
            let (_, first) = mutate(text, rng);
            match String::from_utf8(first) {
                Ok(t)
                    if !t.is_empty() && !numbers(&t).is_empty() && !field_names(&t).is_empty() =>
                {
                    let (_, second) = mutate(&t, rng);
                    ("double", second)
                }
                Ok(t) => ("double", t.into_bytes()),
                Err(e) => ("double", e.into_bytes()),
            }
        }
    }
}

/// The outcome of one case.
enum Outcome {
    Accepted,
    Rejected(ScenarioError),
    /// Accepted by validation, but `check`'s derived quantities failed with this message.
    DeriveFailed(String),
}

/// Run one case in a thread with the time limit; `Err` on panic or time-out.
fn run_case(bytes: Vec<u8>, path: PathBuf) -> Result<Outcome, String> {
    let (tx, rx) = mpsc::channel();
    let base = path.parent().unwrap().to_path_buf();
    let handle = std::thread::spawn(move || {
        let r = match parse_scenario_bytes(&bytes, &path) {
            Ok(s) => match hotfrac_cli::check::derive(&s, &base) {
                Ok(_) => Outcome::Accepted,
                Err(e) => Outcome::DeriveFailed(format!("{e:#}")),
            },
            Err(e) => Outcome::Rejected(e),
        };
        let _ = tx.send(r);
    });
    match rx.recv_timeout(LIMIT) {
        Ok(r) => {
            let _ = handle.join();
            Ok(r)
        }
        Err(mpsc::RecvTimeoutError::Timeout) => Err(format!("no answer within {LIMIT:?}")),
        Err(mpsc::RecvTimeoutError::Disconnected) => match handle.join() {
            Err(p) => Err(format!(
                "panic: {}",
                p.downcast_ref::<String>()
                    .cloned()
                    .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_default()
            )),
            Ok(()) => Err("the case thread ended without an answer".into()),
        },
    }
}

#[test]
fn mutated_scenarios_never_panic_or_hang_and_every_rejection_is_placed() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "ron"))
        .collect();
    files.sort();
    assert!(files.len() >= 10, "{files:?}");
    let start = Instant::now();
    let mut rng = Rng(0x5EED_0011);
    let mut by_kind: BTreeMap<&str, [usize; 2]> = BTreeMap::new();
    let mut rejected: BTreeMap<&str, usize> = BTreeMap::new();
    let mut accepted = 0;
    let mut failures = Vec::new();
    let mut cases = 0;
    for file in &files {
        let text = std::fs::read_to_string(file).unwrap();
        // The unmutated file is accepted.
        match run_case(text.clone().into_bytes(), file.clone()) {
            Ok(Outcome::Accepted) => {}
            Ok(Outcome::Rejected(e)) => panic!("{} refused: {e}", file.display()),
            Ok(Outcome::DeriveFailed(e)) => panic!("{} derive failed: {e}", file.display()),
            Err(e) => panic!("{}: {e}", file.display()),
        }
        for _ in 0..PER_FILE {
            cases += 1;
            let (kind, bytes) = mutate(&text, &mut rng);
            let utf8_error = std::str::from_utf8(&bytes).err().map(|e| e.valid_up_to());
            let case = format!("{} / {kind} #{cases}", file.display());
            let entry = by_kind.entry(kind).or_default();
            match run_case(bytes, file.clone()) {
                Err(e) => failures.push(format!("{case}: {e}")),
                Ok(Outcome::Accepted) => {
                    entry[0] += 1;
                    accepted += 1;
                    if utf8_error.is_some() {
                        failures.push(format!("{case}: non-UTF-8 bytes were accepted"));
                    }
                }
                Ok(Outcome::DeriveFailed(e)) => {
                    failures.push(format!("{case}: accepted, but `check` failed: {e}"))
                }
                Ok(Outcome::Rejected(e)) => {
                    entry[1] += 1;
                    assert!(
                        !e.problems.is_empty(),
                        "{case}: a rejection without a problem"
                    );
                    let msg = e.to_string();
                    let class = if let Some(at) = utf8_error {
                        if !(msg.contains("not UTF-8")
                            && msg.contains(&format!("byte offset {at}")))
                        {
                            failures
                                .push(format!("{case}: UTF-8 message without offset {at}: {msg}"));
                        }
                        "not UTF-8 (byte offset)"
                    } else if e.problems.iter().all(|p| {
                        p.message.starts_with("field `") && p.message.contains(" is not allowed: ")
                    }) {
                        "out of range (field)"
                    } else {
                        "syntax or type (line:column)"
                    };
                    for p in &e.problems {
                        let placed = p.line.is_some() && p.column.is_some();
                        let named = p.message.contains("field `") || p.message.contains('`');
                        if !(placed || named) {
                            failures.push(format!("{case}: neither placed nor named: {msg}"));
                        }
                        if p.message.len() > 2000 || p.message.contains("0000000000000000") {
                            failures.push(format!("{case}: overlong message: {}", p.message));
                        }
                    }
                    if class == "syntax or type (line:column)" {
                        // The parser always knows where it stopped.
                        for p in &e.problems {
                            if p.line.is_none() || p.column.is_none() {
                                failures.push(format!(
                                    "{case}: a parse error without line:column: {msg}"
                                ));
                            }
                        }
                    }
                    *rejected.entry(class).or_default() += 1;
                }
            }
        }
    }
    let elapsed = start.elapsed();
    println!(
        "fuzz corpus: {cases} mutations of {} files (seed 0x5EED0011), {:.1} s",
        files.len(),
        elapsed.as_secs_f64()
    );
    println!("  accepted {accepted}");
    for (class, n) in &rejected {
        println!("  rejected, {class}: {n}");
    }
    for (kind, [a, r]) in &by_kind {
        println!("  mutation {kind:<15} accepted {a:>3}  rejected {r:>3}");
    }
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
    assert!(cases >= 300, "{cases}");
    // Every class is exercised (a fuzz corpus that only hits one branch shows nothing).
    assert!(accepted > 0);
    for class in [
        "not UTF-8 (byte offset)",
        "out of range (field)",
        "syntax or type (line:column)",
    ] {
        assert!(
            rejected.get(class).copied().unwrap_or(0) > 0,
            "no case of {class}"
        );
    }
    assert!(elapsed < Duration::from_secs(40), "{elapsed:?}");
}
