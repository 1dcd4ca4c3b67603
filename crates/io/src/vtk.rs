//! ParaView files of a run: VTK XML PolyData (`.vtp`) written with the `vtkio` crate, and a
//! ParaView collection (`.pvd`) that makes them a time series.
//!
//! [`write_run_vtk`] writes, into the run directory (each file atomically, the collection last):
//!
//! * `vtk/particles_NNNN.vtp`, one per particle snapshot ([`RunRecord::frames`]): every disc
//!   as a point (z = 0) with a vertex cell, point data `radius_m` and every per-particle field
//!   of the frame under its own name (`speed_m_s`, `sigma3_mpa`, `temperature_c` when present,
//!   and any field added later);
//! * `vtk/cracks_NNNN.vtp`: the cracks formed by the time of snapshot NNNN as line cells, each a
//!   segment through the crack's midpoint, perpendicular to the line joining its two discs in
//!   that snapshot and as long as the smaller diameter (as in `cracks.png`), with cell data
//!   `width_m` (ω of Eq. 28, measured at the end of the run), `mode` (0 tensile, 1 shear),
//!   `cause` (0 mechanical, 1 thermal, 2 hydraulic), `dn_m`, `ds_m` and `time_s`;
//! * `vtk/walls.vtp`: the initial specimen box ([`RunRecord::specimen_box`]) as four line
//!   cells (bottom, right, top, left; cell data `wall`: 0 … 3);
//! * `run.pvd`: the collection. Each snapshot's time holds three parts, particles (part 0),
//!   cracks (part 1) and walls (part 2), so `paraview DIR/run.pvd` opens the whole run as one
//!   multiblock time series;
//! * for every physics record with frames (e.g. `thermal`): `vtk/<name>_NNNN.vtp` for its
//!   snapshots and `<name>.pvd` (on that record's clock: real time for the thermal one);
//! * for every physics record with cells (the `fluid` domains): `vtk/<name>_cells_NNNN.vtp`,
//!   one per cell frame, each domain a polygon cell with the frame's fields as cell data
//!   (`pressure_mpa`, `saturation`; [`cells_polydata`]). A record on the mechanical clock adds
//!   them to `run.pvd` as part 3 (the next record with cells part 4, …) at the time of the
//!   particle snapshot of the same step (else the cell frame's own time); a record on the
//!   thermal clock gets its own `<name>_cells.pvd`.
//!
//! `vtkio` is used rather than hand-written XML: it writes and reads the VTK XML formats
//! (base64 binary data arrays with their size headers, the layout ParaView expects), so the
//! tests read the files back with an independent parser. The `.pvd` collection is a ParaView
//! convention that `vtkio` does not cover; it is a few lines of XML written here.

use crate::atomic::write_atomic;
use crate::error::IoError;
use hotfrac_core::record::{
    CellFrame, CrackCause, CrackMode, CrackRow, ParticleFrame, RecordClock, RunRecord,
};
use std::path::{Path, PathBuf};
use vtkio::model::{
    Attribute, Attributes, ByteOrder, DataSet, PolyDataPiece, Version, VertexNumbers, Vtk,
};

/// The name of the radius array of the particle files.
pub const RADIUS_FIELD: &str = "radius_m";

/// The name of the pressure array of [`domains_polydata`].
pub const PRESSURE_FIELD: &str = "pressure_pa";

/// A one-piece PolyData data set.
fn polydata(title: &str, piece: PolyDataPiece) -> Vtk {
    Vtk {
        version: Version::new((1, 0)),
        title: title.to_string(),
        byte_order: ByteOrder::LittleEndian,
        file_path: None,
        data: DataSet::inline(piece),
    }
}

/// Cells of `sizes[k]` consecutive points each (vertices, lines or polygons).
fn cells(sizes: impl Iterator<Item = usize>) -> VertexNumbers {
    let mut connectivity = Vec::new();
    let mut offsets = Vec::new();
    let mut next = 0u64;
    for n in sizes {
        connectivity.extend(next..next + n as u64);
        next += n as u64;
        offsets.push(next);
    }
    VertexNumbers::XML {
        connectivity,
        offsets,
    }
}

/// A scalar array.
fn scalars(name: &str, values: Vec<f64>) -> Attribute {
    Attribute::scalars(name, 1).with_data(values)
}

/// The particles of one snapshot: points with vertex cells, `radius_m` and every field of the
/// frame as point data. A field whose length is not the number of particles is an error.
pub fn particles_polydata(frame: &ParticleFrame) -> Result<Vtk, String> {
    let n = frame.x.len();
    if frame.y.len() != n || frame.radius.len() != n {
        return Err(format!(
            "frame at step {}: {} x, {} y and {} radii",
            frame.step,
            n,
            frame.y.len(),
            frame.radius.len()
        ));
    }
    let mut points = Vec::with_capacity(3 * n);
    for k in 0..n {
        points.extend([frame.x[k], frame.y[k], 0.0]);
    }
    let mut point = vec![scalars(RADIUS_FIELD, frame.radius.clone())];
    for (name, values) in &frame.fields {
        if values.len() != n {
            return Err(format!(
                "frame at step {}: field `{name}` has {} values for {n} particles",
                frame.step,
                values.len()
            ));
        }
        point.push(scalars(name, values.clone()));
    }
    Ok(polydata(
        &format!("particles at t = {:e} s, step {}", frame.time_s, frame.step),
        PolyDataPiece {
            points: points.into(),
            verts: Some(cells(std::iter::repeat_n(1, n))),
            data: Attributes {
                point,
                cell: Vec::new(),
            },
            ..Default::default()
        },
    ))
}

/// The end points of a crack's segment in `frame`: through its midpoint, perpendicular to the
/// line joining its discs, as long as the smaller diameter. A crack whose discs are not in the
/// frame gets a zero-length segment at its midpoint.
fn crack_segment(c: &CrackRow, frame: &ParticleFrame) -> [[f64; 2]; 2] {
    let (i, j) = (c.i as usize, c.j as usize);
    let n = frame.x.len().min(frame.y.len()).min(frame.radius.len());
    if i >= n || j >= n {
        return [[c.x, c.y], [c.x, c.y]];
    }
    let (dx, dy) = (frame.x[j] - frame.x[i], frame.y[j] - frame.y[i]);
    let len = (dx * dx + dy * dy).sqrt();
    let (ux, uy) = if len > 0.0 {
        (dx / len, dy / len)
    } else {
        (1.0, 0.0)
    };
    let half = frame.radius[i].min(frame.radius[j]);
    // Perpendicular to (ux, uy).
    let (tx, ty) = (-uy * half, ux * half);
    [[c.x - tx, c.y - ty], [c.x + tx, c.y + ty]]
}

/// The cracks as line cells on the geometry of `frame`, with cell data `width_m`, `mode`
/// (0 tensile, 1 shear), `cause` (0 mechanical, 1 thermal, 2 hydraulic), `dn_m`, `ds_m` and
/// `time_s`.
pub fn cracks_polydata(cracks: &[CrackRow], frame: &ParticleFrame) -> Vtk {
    let mut points = Vec::with_capacity(6 * cracks.len());
    for c in cracks {
        for p in crack_segment(c, frame) {
            points.extend([p[0], p[1], 0.0]);
        }
    }
    let col = |f: fn(&CrackRow) -> f64| cracks.iter().map(f).collect::<Vec<f64>>();
    let cell = vec![
        scalars("width_m", col(|c| c.width_m)),
        Attribute::scalars("mode", 1).with_data(
            cracks
                .iter()
                .map(|c| match c.mode {
                    CrackMode::Tensile => 0i32,
                    CrackMode::Shear => 1,
                })
                .collect::<Vec<i32>>(),
        ),
        Attribute::scalars("cause", 1).with_data(
            cracks
                .iter()
                .map(|c| match c.cause {
                    CrackCause::Mechanical => 0i32,
                    CrackCause::Thermal => 1,
                    CrackCause::Hydraulic => 2,
                    CrackCause::Cooling => 3,
                })
                .collect::<Vec<i32>>(),
        ),
        scalars("dn_m", col(|c| c.dn_m)),
        scalars("ds_m", col(|c| c.ds_m)),
        scalars("time_s", col(|c| c.time_s)),
    ];
    polydata(
        &format!("{} cracks at step {}", cracks.len(), frame.step),
        PolyDataPiece {
            points: points.into(),
            lines: Some(cells(std::iter::repeat_n(2, cracks.len()))),
            data: Attributes {
                point: Vec::new(),
                cell,
            },
            ..Default::default()
        },
    )
}

/// The walls of the box `[xmin, ymin, xmax, ymax]` as four line cells: bottom, right, top,
/// left (cell data `wall` = 0, 1, 2, 3).
pub fn walls_polydata(b: [f64; 4]) -> Vtk {
    let corners = [[b[0], b[1]], [b[2], b[1]], [b[2], b[3]], [b[0], b[3]]];
    let mut points = Vec::with_capacity(24);
    for k in 0..4 {
        for p in [corners[k], corners[(k + 1) % 4]] {
            points.extend([p[0], p[1], 0.0]);
        }
    }
    polydata(
        "walls",
        PolyDataPiece {
            points: points.into(),
            lines: Some(cells(std::iter::repeat_n(2, 4))),
            data: Attributes {
                point: Vec::new(),
                cell: vec![Attribute::scalars("wall", 1).with_data(vec![0i32, 1, 2, 3])],
            },
            ..Default::default()
        },
    )
}

/// Fluid domains as closed polygons (one polygon cell per domain, vertices `[x, y]` in m, in
/// order) with cell data `pressure_pa`. Every domain needs at least three vertices, finite
/// coordinates and one pressure.
pub fn domains_polydata(polygons: &[Vec<[f64; 2]>], pressure_pa: &[f64]) -> Result<Vtk, String> {
    polygons_polydata("fluid domains", polygons, &[(PRESSURE_FIELD, pressure_pa)])
}

/// The polygons of a cell frame (a physics record's domains) as polygon cells with every field
/// of the frame as cell data under its own name (`pressure_mpa`, `saturation`); see
/// [`domains_polydata`] for what a polygon needs.
pub fn cells_polydata(name: &str, cells: &CellFrame) -> Result<Vtk, String> {
    let polygons: Vec<Vec<[f64; 2]>> = crate::plot::cell_polygons(cells)?
        .into_iter()
        .map(|p| p.into_iter().map(|(x, y)| [x, y]).collect())
        .collect();
    let fields: Vec<(&str, &[f64])> = cells
        .fields
        .iter()
        .map(|(n, v)| (n.as_str(), v.as_slice()))
        .collect();
    polygons_polydata(
        &format!(
            "{name} cells at t = {:e} s, step {}",
            cells.time_s, cells.step
        ),
        &polygons,
        &fields,
    )
    .map_err(|m| format!("{name} cells at step {}: {m}", cells.step))
}

/// Closed polygons as polygon cells with one value per polygon in each of `fields`.
fn polygons_polydata(
    title: &str,
    polygons: &[Vec<[f64; 2]>],
    fields: &[(&str, &[f64])],
) -> Result<Vtk, String> {
    for (name, values) in fields {
        if polygons.len() != values.len() {
            let what = if *name == PRESSURE_FIELD {
                "pressures".to_string()
            } else {
                format!("values of `{name}`")
            };
            return Err(format!(
                "{} domains but {} {what}",
                polygons.len(),
                values.len()
            ));
        }
    }
    let mut points = Vec::new();
    for (k, poly) in polygons.iter().enumerate() {
        if poly.len() < 3 {
            return Err(format!(
                "domain {k} has {} vertices; a polygon needs 3",
                poly.len()
            ));
        }
        for p in poly {
            if !(p[0].is_finite() && p[1].is_finite()) {
                return Err(format!("domain {k} has a non-finite vertex {p:?}"));
            }
            points.extend([p[0], p[1], 0.0]);
        }
    }
    Ok(polydata(
        title,
        PolyDataPiece {
            points: points.into(),
            polys: Some(cells(polygons.iter().map(Vec::len))),
            data: Attributes {
                point: Vec::new(),
                cell: fields.iter().map(|(n, v)| scalars(n, v.to_vec())).collect(),
            },
            ..Default::default()
        },
    ))
}

/// Write a data set as VTK XML to `path` (atomically).
pub fn write_vtk(path: &Path, vtk: Vtk) -> Result<(), IoError> {
    let mut bytes = Vec::new();
    vtk.write_xml(&mut bytes)
        .map_err(|e| IoError::format(path, format!("VTK XML: {e}")))?;
    write_atomic(path, &bytes)
}

/// Write domains (see [`domains_polydata`]) to `path` as a `.vtp` file (atomically).
pub fn write_domains_vtk(
    path: &Path,
    polygons: &[Vec<[f64; 2]>],
    pressure_pa: &[f64],
) -> Result<(), IoError> {
    let vtk = domains_polydata(polygons, pressure_pa).map_err(|m| IoError::format(path, m))?;
    write_vtk(path, vtk)
}

/// Read a VTK XML PolyData file back (the first piece).
pub fn read_polydata(path: &Path) -> Result<PolyDataPiece, IoError> {
    let vtk = Vtk::import(path).map_err(|e| IoError::format(path, format!("VTK: {e}")))?;
    match vtk.data {
        DataSet::PolyData { mut pieces, .. } if !pieces.is_empty() => match pieces.swap_remove(0) {
            vtkio::model::Piece::Inline(p) => Ok(*p),
            _ => Err(IoError::format(path, "the PolyData piece is not inline")),
        },
        _ => Err(IoError::format(path, "not a PolyData file with a piece")),
    }
}

/// One data set of a `.pvd` collection: time, part and file (relative to the collection).
#[derive(Clone, Debug, PartialEq)]
pub struct PvdEntry {
    /// Time of the data set, s.
    pub time_s: f64,
    /// Part index (data sets of one time with different parts form one multiblock).
    pub part: usize,
    /// File name relative to the `.pvd` file, with `/` separators.
    pub file: String,
}

/// Write a ParaView collection (`.pvd`) of `entries` to `path` (atomically).
pub fn write_pvd(path: &Path, entries: &[PvdEntry]) -> Result<(), IoError> {
    let mut x = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" \
         byte_order=\"LittleEndian\">\n  <Collection>\n",
    );
    for e in entries {
        if e.file.contains(['"', '<', '>', '&']) {
            return Err(IoError::format(
                path,
                format!("file name {:?} cannot be written in XML", e.file),
            ));
        }
        // `{:e}` is the shortest text that reads back as the same f64.
        x.push_str(&format!(
            "    <DataSet timestep=\"{:e}\" group=\"\" part=\"{}\" file=\"{}\"/>\n",
            e.time_s, e.part, e.file
        ));
    }
    x.push_str("  </Collection>\n</VTKFile>\n");
    write_atomic(path, x.as_bytes())
}

/// Read the entries of a `.pvd` collection written by [`write_pvd`].
pub fn read_pvd(path: &Path) -> Result<Vec<PvdEntry>, IoError> {
    let text = std::fs::read_to_string(path).map_err(|e| IoError::os(path, "read", e))?;
    let attr = |line: &str, name: &str| -> Option<String> {
        let key = format!("{name}=\"");
        let start = line.find(&key)? + key.len();
        let end = line[start..].find('"')? + start;
        Some(line[start..end].to_string())
    };
    let mut out = Vec::new();
    for (k, line) in text.lines().enumerate() {
        if !line.trim_start().starts_with("<DataSet") {
            continue;
        }
        let bad = |what: &str| IoError::format(path, format!("line {}: {what}", k + 1));
        let time_s = attr(line, "timestep")
            .and_then(|t| t.parse().ok())
            .ok_or_else(|| bad("no numeric `timestep`"))?;
        let part = attr(line, "part")
            .and_then(|t| t.parse().ok())
            .ok_or_else(|| bad("no integer `part`"))?;
        let file = attr(line, "file").ok_or_else(|| bad("no `file`"))?;
        out.push(PvdEntry { time_s, part, file });
    }
    Ok(out)
}

/// Write the ParaView files of a run into `dir` (see the module documentation) and return the
/// collections written (`run.pvd`, `<name>.pvd` for each physics record with frames and
/// `<name>_cells.pvd` for each one with cells on the thermal clock). A run without
/// particle snapshots writes only `vtk/walls.vtp` and an empty `run.pvd`.
pub fn write_run_vtk(dir: &Path, run: &RunRecord) -> Result<Vec<PathBuf>, IoError> {
    let sub = dir.join("vtk");
    std::fs::create_dir_all(&sub).map_err(|e| IoError::os(&sub, "create directory", e))?;
    write_vtk(&sub.join("walls.vtp"), walls_polydata(run.specimen_box))?;
    let mut entries = Vec::new();
    for (k, frame) in run.frames.iter().enumerate() {
        let name = format!("particles_{k:04}.vtp");
        let path = sub.join(&name);
        let vtk = particles_polydata(frame).map_err(|m| IoError::format(&path, m))?;
        write_vtk(&path, vtk)?;
        let formed: Vec<CrackRow> = run
            .cracks
            .iter()
            .filter(|c| c.time_s <= frame.time_s)
            .cloned()
            .collect();
        let cracks = format!("cracks_{k:04}.vtp");
        write_vtk(&sub.join(&cracks), cracks_polydata(&formed, frame))?;
        for (part, file) in [(0, name), (1, cracks), (2, "walls.vtp".to_string())] {
            entries.push(PvdEntry {
                time_s: frame.time_s,
                part,
                file: format!("vtk/{file}"),
            });
        }
    }
    let mut written = Vec::new();
    // Every physics record with frames as `<name>.pvd` (one path for any physics).
    for rec in run.physics.iter().filter(|p| !p.frames.is_empty()) {
        let mut t_entries = Vec::new();
        for (k, frame) in rec.frames.iter().enumerate() {
            let name = format!("{}_{k:04}.vtp", rec.name);
            let path = sub.join(&name);
            let vtk = particles_polydata(frame).map_err(|m| IoError::format(&path, m))?;
            write_vtk(&path, vtk)?;
            t_entries.push(PvdEntry {
                time_s: frame.time_s,
                part: 0,
                file: format!("vtk/{name}"),
            });
        }
        let p = dir.join(format!("{}.pvd", rec.name));
        write_pvd(&p, &t_entries)?;
        written.push(p);
    }
    // Every physics record's cells: on the mechanical clock, parts of `run.pvd` (at the time of
    // the particle snapshot of the same step, so they open with it); else `<name>_cells.pvd`.
    let with_cells = run.physics.iter().filter(|p| !p.cells.is_empty());
    for (r, rec) in with_cells.enumerate() {
        let mut c_entries = Vec::new();
        for (k, c) in rec.cells.iter().enumerate() {
            let name = format!("{}_cells_{k:04}.vtp", rec.name);
            let path = sub.join(&name);
            let vtk = cells_polydata(&rec.name, c).map_err(|m| IoError::format(&path, m))?;
            write_vtk(&path, vtk)?;
            let mechanical = rec.clock == RecordClock::Mechanical;
            let time_s = match run.frames.iter().find(|f| f.step == c.step) {
                Some(f) if mechanical => f.time_s,
                _ => c.time_s,
            };
            c_entries.push(PvdEntry {
                time_s,
                part: if mechanical { 3 + r } else { 0 },
                file: format!("vtk/{name}"),
            });
        }
        if rec.clock == RecordClock::Mechanical {
            entries.extend(c_entries);
        } else {
            let p = dir.join(format!("{}_cells.pvd", rec.name));
            write_pvd(&p, &c_entries)?;
            written.push(p);
        }
    }
    let p = dir.join("run.pvd");
    write_pvd(&p, &entries)?;
    written.insert(0, p);
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::test_dir;
    use hotfrac_core::record::{PhysicsRecord, RecordClock, Summary, THERMAL};
    use vtkio::model::IOBuffer;

    fn frame(time_s: f64, step: u64, temperature: bool) -> ParticleFrame {
        let mut f = ParticleFrame {
            time_s,
            step,
            x: vec![0.0, 1.0e-3, 0.5e-3],
            y: vec![0.0, 0.0, 0.9e-3],
            radius: vec![0.5e-3, 0.4e-3, 0.45e-3],
            fields: vec![
                ("speed_m_s".into(), vec![0.1, 0.2, 0.3 + time_s]),
                ("sigma3_mpa".into(), vec![-1.5, 2.25, 3.125]),
            ],
        };
        if temperature {
            f.fields
                .push(("temperature_c".into(), vec![25.0, 300.5, 600.0]));
        }
        f
    }

    fn crack(time_s: f64, mode: CrackMode, i: u32, j: u32, width_m: f64) -> CrackRow {
        CrackRow {
            time_s,
            x: 0.5e-3,
            y: 0.0,
            mode,
            i,
            j,
            dn_m: 0.6 * width_m,
            ds_m: 0.8 * width_m,
            width_m,
            cause: if mode == CrackMode::Shear {
                CrackCause::Thermal
            } else {
                CrackCause::Mechanical
            },
        }
    }

    fn record() -> RunRecord {
        RunRecord {
            scenario: "vtk_test".into(),
            frames: vec![frame(0.0, 0, true), frame(2.0e-3, 400, true)],
            cracks: vec![
                crack(1.0e-3, CrackMode::Tensile, 0, 1, 2.0e-6),
                crack(3.0e-3, CrackMode::Shear, 1, 2, 5.0e-6),
            ],
            specimen_box: [0.0, -0.5e-3, 1.5e-3, 1.4e-3],
            summary: Summary::default(),
            physics: vec![PhysicsRecord {
                frames: vec![frame(10.0, 0, true)],
                ..PhysicsRecord::new(THERMAL, RecordClock::Thermal)
            }],
            ..Default::default()
        }
    }

    fn f64s(b: &IOBuffer) -> Vec<f64> {
        b.clone().cast_into::<f64>().expect("a numeric buffer")
    }

    /// The array named `name` among `attrs`.
    fn array(attrs: &[Attribute], name: &str) -> Vec<f64> {
        for a in attrs {
            if let Attribute::DataArray(d) = a {
                if d.name == name {
                    return f64s(&d.data);
                }
            }
        }
        panic!("no array `{name}`")
    }

    fn counts(v: &Option<VertexNumbers>) -> (usize, Vec<u64>, Vec<u64>) {
        match v {
            Some(VertexNumbers::XML {
                connectivity,
                offsets,
            }) => (offsets.len(), connectivity.clone(), offsets.clone()),
            Some(VertexNumbers::Legacy {
                num_cells,
                vertices,
            }) => (
                *num_cells as usize,
                vertices.iter().map(|&v| v as u64).collect(),
                vec![],
            ),
            None => (0, vec![], vec![]),
        }
    }

    #[test]
    fn a_run_reads_back_with_counts_and_values() {
        let dir = test_dir("vtk_run");
        let run = record();
        let written = write_run_vtk(&dir, &run).unwrap();
        assert_eq!(written, [dir.join("run.pvd"), dir.join("thermal.pvd")]);
        let entries = read_pvd(&dir.join("run.pvd")).unwrap();
        assert_eq!(entries.len(), 6);
        assert_eq!(entries[3].time_s, 2.0e-3);
        assert_eq!(
            entries.iter().map(|e| e.part).collect::<Vec<_>>(),
            [0, 1, 2, 0, 1, 2]
        );
        // Particles of the second frame: 3 points with 3 vertex cells and their fields.
        let p = read_polydata(&dir.join(&entries[3].file)).unwrap();
        assert_eq!(p.num_points(), 3);
        let (n, conn, off) = counts(&p.verts);
        assert_eq!((n, conn, off), (3, vec![0, 1, 2], vec![1, 2, 3]));
        let pts = f64s(&p.points);
        assert_eq!(pts, [0.0, 0.0, 0.0, 1.0e-3, 0.0, 0.0, 0.5e-3, 0.9e-3, 0.0]);
        assert_eq!(
            array(&p.data.point, RADIUS_FIELD),
            [0.5e-3, 0.4e-3, 0.45e-3]
        );
        assert_eq!(array(&p.data.point, "speed_m_s"), [0.1, 0.2, 0.3 + 2.0e-3]);
        assert_eq!(array(&p.data.point, "sigma3_mpa"), [-1.5, 2.25, 3.125]);
        assert_eq!(array(&p.data.point, "temperature_c"), [25.0, 300.5, 600.0]);
        // Cracks: none at t = 0, the first one (formed at 1 ms) at 2 ms.
        let c0 = read_polydata(&dir.join(&entries[1].file)).unwrap();
        assert_eq!(counts(&c0.lines).0, 0);
        let c = read_polydata(&dir.join(&entries[4].file)).unwrap();
        assert_eq!(counts(&c.lines).0, 1);
        assert_eq!(c.num_points(), 2);
        assert_eq!(array(&c.data.cell, "width_m"), [2.0e-6]);
        assert_eq!(array(&c.data.cell, "mode"), [0.0]);
        assert_eq!(array(&c.data.cell, "cause"), [0.0]);
        assert_eq!(array(&c.data.cell, "dn_m"), [0.6 * 2.0e-6]);
        // The segment is vertical (discs 0 and 1 lie on the x axis), through the midpoint,
        // as long as the smaller diameter (0.8 mm).
        let s = f64s(&c.points);
        assert!(
            (s[0] - 0.5e-3).abs() < 1e-18 && (s[3] - 0.5e-3).abs() < 1e-18,
            "{s:?}"
        );
        assert!(((s[4] - s[1]).abs() - 0.8e-3).abs() < 1e-15, "{s:?}");
        // Walls: 4 lines over the box corners.
        let w = read_polydata(&dir.join("vtk/walls.vtp")).unwrap();
        assert_eq!(counts(&w.lines).0, 4);
        let wp = f64s(&w.points);
        assert_eq!(&wp[0..6], &[0.0, -0.5e-3, 0.0, 1.5e-3, -0.5e-3, 0.0]);
        assert_eq!(array(&w.data.cell, "wall"), [0.0, 1.0, 2.0, 3.0]);
        // The thermal series.
        let t = read_pvd(&dir.join("thermal.pvd")).unwrap();
        assert_eq!(t.len(), 1);
        assert_eq!(t[0].time_s, 10.0);
        let tp = read_polydata(&dir.join(&t[0].file)).unwrap();
        assert_eq!(array(&tp.data.point, "speed_m_s"), [0.1, 0.2, 0.3 + 10.0]);
        // No temporary file is left.
        for e in std::fs::read_dir(dir.join("vtk")).unwrap() {
            let name = e.unwrap().file_name().into_string().unwrap();
            assert!(name.ends_with(".vtp") && !name.contains("tmp"), "{name}");
        }
    }

    #[test]
    fn domains_with_pressure_read_back() {
        let dir = test_dir("vtk_domains");
        let path = dir.join("domains.vtp");
        let polys = vec![
            vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]],
            vec![[2.0, 0.0], [3.0, 0.0], [3.0, 1.0], [2.0, 1.0]],
        ];
        write_domains_vtk(&path, &polys, &[1.5e6, 2.5e6]).unwrap();
        let p = read_polydata(&path).unwrap();
        assert_eq!(p.num_points(), 7);
        let (n, conn, off) = counts(&p.polys);
        assert_eq!(n, 2);
        assert_eq!(conn, (0..7).collect::<Vec<u64>>());
        assert_eq!(off, [3, 7]);
        assert_eq!(array(&p.data.cell, PRESSURE_FIELD), [1.5e6, 2.5e6]);
        assert_eq!(f64s(&p.points)[9..12], [2.0, 0.0, 0.0]);
        // Mismatched or degenerate input is an error naming the file, not a panic.
        let e = write_domains_vtk(&path, &polys, &[1.0]).unwrap_err();
        assert!(e.to_string().contains("2 domains but 1 pressures"), "{e}");
        let e = write_domains_vtk(&path, &[vec![[0.0, 0.0], [1.0, 0.0]]], &[1.0]).unwrap_err();
        assert!(e.to_string().contains("needs 3"), "{e}");
        // The earlier file is untouched by the failed writes.
        assert_eq!(read_polydata(&path).unwrap().num_points(), 7);
    }

    #[test]
    fn cells_of_a_physics_record_read_back_as_parts_of_the_run() {
        let dir = test_dir("vtk_cells");
        let mut run = record();
        let cells = |time_s: f64, step: u64, p: f64| CellFrame {
            time_s,
            step,
            offsets: vec![0, 3, 7],
            x: vec![0.0, 1.0e-3, 0.5e-3, 2.0e-3, 3.0e-3, 3.0e-3, 2.0e-3],
            y: vec![0.0, 0.0, 0.9e-3, 0.0, 0.0, 1.0e-3, 1.0e-3],
            fields: vec![
                ("pressure_mpa".into(), vec![p, 0.0]),
                ("saturation".into(), vec![1.0 + 1e-4, 0.25]),
            ],
        };
        // Fluid cells at the two particle snapshots' steps (on their own clock's times).
        run.physics.push(PhysicsRecord {
            cells: vec![cells(5.0, 0, 0.0), cells(7.0, 400, 12.5)],
            ..PhysicsRecord::new("fluid", RecordClock::Mechanical)
        });
        let written = write_run_vtk(&dir, &run).unwrap();
        assert_eq!(written, [dir.join("run.pvd"), dir.join("thermal.pvd")]);
        let entries = read_pvd(&dir.join("run.pvd")).unwrap();
        assert_eq!(entries.len(), 8);
        let parts: Vec<&PvdEntry> = entries.iter().filter(|e| e.part == 3).collect();
        assert_eq!(parts.len(), 2);
        // At the time of the particle snapshot of the same step, so it opens with it.
        assert_eq!(parts[1].time_s, 2.0e-3);
        assert_eq!(parts[1].file, "vtk/fluid_cells_0001.vtp");
        let c = read_polydata(&dir.join(&parts[1].file)).unwrap();
        let (n, conn, off) = counts(&c.polys);
        assert_eq!((n, off), (2, vec![3, 7]));
        assert_eq!(conn, (0..7).collect::<Vec<u64>>());
        assert_eq!(f64s(&c.points)[15..18], [3.0e-3, 1.0e-3, 0.0]);
        assert_eq!(array(&c.data.cell, "pressure_mpa"), [12.5, 0.0]);
        assert_eq!(array(&c.data.cell, "saturation"), [1.0 + 1e-4, 0.25]);
        // On the thermal clock: its own collection at its own times.
        run.physics[1].clock = RecordClock::Thermal;
        let dir = test_dir("vtk_cells_thermal");
        let written = write_run_vtk(&dir, &run).unwrap();
        assert_eq!(written[2], dir.join("fluid_cells.pvd"));
        let own = read_pvd(&written[2]).unwrap();
        assert_eq!(
            own.iter().map(|e| (e.time_s, e.part)).collect::<Vec<_>>(),
            [(5.0, 0), (7.0, 0)]
        );
        assert_eq!(read_pvd(&written[0]).unwrap().len(), 6);
        // A bad cell frame is an error naming the file.
        run.physics[1].cells[0].fields[1].1.pop();
        let e = write_run_vtk(&dir, &run).unwrap_err().to_string();
        assert!(
            e.contains("fluid_cells_0000.vtp") && e.contains("2 domains but 1 values"),
            "{e}"
        );
    }

    #[test]
    fn inconsistent_frames_are_errors() {
        let mut f = frame(0.0, 5, false);
        f.fields[0].1.pop();
        let e = particles_polydata(&f).unwrap_err();
        assert!(
            e.contains("speed_m_s") && e.contains("2 values for 3"),
            "{e}"
        );
        let dir = test_dir("vtk_bad_frame");
        let run = RunRecord {
            frames: vec![f],
            ..record()
        };
        let e = write_run_vtk(&dir, &run).unwrap_err();
        assert!(e.to_string().contains("particles_0000.vtp"), "{e}");
    }
}
