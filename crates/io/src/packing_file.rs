//! Packing files: hotfrac's own packing (JSON of [`Packing`]) and plain `x y r` tables.
//!
//! A table has one disc per line, three numbers in metres separated by spaces, tabs or commas;
//! blank lines and lines starting with `#` are skipped. Bonds are installed by the same gap rule
//! as generated packings ([`hotfrac_packing::install_bonds`]).

use crate::atomic::write_atomic;
use crate::error::IoError;
use hotfrac_core::Vec2;
use hotfrac_packing::{from_discs, Packing};
use std::path::Path;

/// Save a packing as JSON (atomic).
pub fn save_packing(path: &Path, p: &Packing) -> Result<(), IoError> {
    let bytes = serde_json::to_vec(p).map_err(|e| IoError::json(path, e))?;
    write_atomic(path, &bytes)
}

/// Load a packing saved by [`save_packing`] and check it is well formed.
pub fn load_packing(path: &Path) -> Result<Packing, IoError> {
    let bytes = std::fs::read(path).map_err(|e| IoError::os(path, "read", e))?;
    let p: Packing = serde_json::from_slice(&bytes).map_err(|e| IoError::json(path, e))?;
    let n = p.pos.len();
    if p.radius.len() != n || p.bond_gap.len() != p.bonds.len() {
        return Err(IoError::format(
            path,
            "the packing's arrays have different lengths (pos/radius or bonds/bond_gap)",
        ));
    }
    if let Some((k, _)) = p
        .bonds
        .iter()
        .enumerate()
        .find(|(_, &(i, j))| i >= j || j as usize >= n)
    {
        return Err(IoError::format(
            path,
            format!("bond #{k} is not a pair i < j of existing particles"),
        ));
    }
    Ok(p)
}

/// Load a plain `x y r` table and install bonds with the gap rule.
pub fn load_table(path: &Path, bond_gap_tolerance: f64, seed: u64) -> Result<Packing, IoError> {
    let text = std::fs::read_to_string(path).map_err(|e| IoError::os(path, "read", e))?;
    let mut pos = Vec::new();
    let mut radius = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        let vals: Vec<&str> = t
            .split(|c: char| c.is_whitespace() || c == ',')
            .filter(|s| !s.is_empty())
            .collect();
        if vals.len() != 3 {
            return Err(IoError::format(
                path,
                format!(
                    "line {}: expected three numbers `x y r` (metres), found {} field(s)",
                    k + 1,
                    vals.len()
                ),
            ));
        }
        let mut v = [0.0; 3];
        for (c, s) in vals.iter().enumerate() {
            v[c] = s.parse::<f64>().map_err(|_| {
                IoError::format(
                    path,
                    format!(
                        "line {}, column `{}`: `{s}` is not a number",
                        k + 1,
                        ["x", "y", "r"][c]
                    ),
                )
            })?;
        }
        if !(v[2] > 0.0 && v.iter().all(|x| x.is_finite())) {
            return Err(IoError::format(
                path,
                format!(
                    "line {}: the radius must be > 0 and all values finite",
                    k + 1
                ),
            ));
        }
        pos.push(Vec2::new(v[0], v[1]));
        radius.push(v[2]);
    }
    if pos.is_empty() {
        return Err(IoError::format(path, "the table holds no discs"));
    }
    from_discs(pos, radius, bond_gap_tolerance, seed)
        .map_err(|e| IoError::format(path, e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("hotfrac-io-pk-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn saved_packings_load_back_identically() {
        let p = hotfrac_packing::hex_lattice(4e-3, 4e-3, 5e-4, 1e-6);
        let d = dir("save");
        save_packing(&d.join("p.json"), &p).unwrap();
        assert_eq!(load_packing(&d.join("p.json")).unwrap(), p);
    }

    #[test]
    fn tables_bond_touching_discs_and_report_bad_lines() {
        let d = dir("table");
        std::fs::write(
            d.join("ok.txt"),
            "# x y r\n0 0 1e-3\n2e-3 0 1e-3\n\n5e-3,0,1e-3\n",
        )
        .unwrap();
        let p = load_table(&d.join("ok.txt"), 1e-3, 1).unwrap();
        assert_eq!(p.pos.len(), 3);
        assert_eq!(p.bonds, vec![(0, 1)]);
        std::fs::write(d.join("bad.txt"), "0 0 1e-3\n1e-3 zero 1e-3\n").unwrap();
        let e = load_table(&d.join("bad.txt"), 1e-3, 1)
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 2") && e.contains("`y`"), "{e}");
    }
}
