//! `run.mcap`: the whole [`RunRecord`] in one MCAP file that opens in Foxglove Studio.
//!
//! | topic | schema (encoding) | messages |
//! | --- | --- | --- |
//! | `/scalars` | `hotfrac.Scalars` (jsonschema) | one JSON object per series row: `{"time_s": .., "<col>": .., ..}` (non-finite values as `null`) |
//! | `/particles` | `foxglove.PointCloud` (protobuf, the schema of the official `foxglove` crate) | one per [`ParticleFrame`]: fields `x, y, z` (z = 0), `radius` and every extra field, all FLOAT64, as raw little-endian bytes |
//! | `/particles_info` | `hotfrac.FrameInfo` (jsonschema) | just before each `/particles` message, at the same log time: `{"time_s", "step"}`, the frame's exact time and step (a Foxglove timestamp holds whole nanoseconds) |
//! | `/cracks` | `hotfrac.Cracks` (jsonschema) | one `{"cracks": [CrackRow, ..]}` at the end of the run (and, while it streams, at most every [`crate::StreamOptions::cracks_every`]) |
//! | `/cracks_scene` | `foxglove.SceneUpdate` (protobuf) | one at the end: a line per crack, perpendicular to its bond, coloured by normalised width (viridis; thermal cracks yellow–red); only when the run has a frame |
//! | `/<name>` | `hotfrac.Physics` (jsonschema) | for each [`PhysicsRecord`] of the run (`thermal`, `fluid`): one JSON object per row of its series, like `/scalars` |
//! | `/<name>_particles`, `/<name>_particles_info` | `foxglove.PointCloud` (protobuf), `hotfrac.FrameInfo` | for each [`PhysicsRecord`] with frames: one per frame, laid out like `/particles` and `/particles_info` (with its fields, e.g. `temperature_c`) |
//! | `/<name>_cells` | `foxglove.SceneUpdate` (protobuf) | for each [`PhysicsRecord`] with cells (the `fluid` domains): one per [`CellFrame`], one entity whose lines are the polygons, each a `LINE_LOOP` through its vertices (z = 0) coloured by `pressure_mpa` (ColorBrewer Blues on the frame's range; dry domains, saturation 0, light grey); logged at the time of the `/particles` snapshot of the same step on the mechanical clock (else at its own time); the entity's metadata (key–value strings) keep the frame exact: `time_s` (shortest exact decimal), `step`, `no_offsets` (`true` for a frame without offsets) and `field.<name>` per field (its values as base64 little-endian FLOAT64) |
//!
//! Why protobuf for the Foxglove messages and JSON for the rest (measured on the UCS run,
//! docs/performance.md): the point clouds are the bulk of the file, and as protobuf their data
//! are raw bytes instead of base64 text; the scalar rows have columns that vary by scene, which
//! JSON with a generated jsonschema describes directly.
//!
//! Every physics record takes the same path: its topics are named after it (the series topic
//! only when its series has columns, the particles and cells topics only when it has frames
//! and cells), its clock is
//! stored under `<name>_clock` in the metadata record (and in its series channel's metadata),
//! and the metadata record lists the names under `physics` (a JSON array) with the stages of
//! each under `<name>_stages`. Log times are `round(time_s · 1e9)` ns. Topics of a record on the thermal clock
//! (real treatment time, hours) and those on the mechanical clock (simulated time of the
//! loading, milliseconds) are two separate time bases that share the file's timeline. The
//! series channels' metadata hold the column names and units (`columns`, `units`, JSON arrays)
//! so that each series reads back in its original column order. A metadata record named
//! `hotfrac` holds `scenario`, `schedule` (lines joined by `\n`), `summary` (JSON),
//! `specimen_box` (JSON array `[xmin, ymin, xmax, ymax]`, m), `physics` and the stages
//! ([`TreatmentStageReport`] arrays). A file written before physics records had names (a
//! `/thermal` topic or a `thermal_stages` key and no `physics` key) reads back with one
//! `thermal` record on the thermal clock; a file with neither has none.

use crate::atomic::with_temp_path;
use crate::{style, IoError};
use ::mcap::records::{MessageHeader, Metadata, Record};
use base64::Engine as _;
use hotfrac_core::record::{
    CellFrame, CrackMode, CrackRow, ParticleFrame, PhysicsRecord, RecordClock, RecordPart,
    RunRecord, ScalarSeries, Summary, TreatmentStageReport, THERMAL,
};
use serde::{Deserialize, Serialize};
use serde_json::{json, Map, Value};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};

/// Topic of the scalar time series.
pub const SCALARS_TOPIC: &str = "/scalars";
/// Topic of the particle snapshots.
pub const PARTICLES_TOPIC: &str = "/particles";
/// Topic of the crack list.
pub const CRACKS_TOPIC: &str = "/cracks";
/// Topic of the crack scene (Foxglove 3D panel).
pub const CRACKS_SCENE_TOPIC: &str = "/cracks_scene";
/// Name of the metadata record holding scenario, schedule, summary and specimen box, written
/// when the run is complete (its presence marks a finished run).
pub const METADATA_NAME: &str = "hotfrac";
/// Name of the metadata record written when a file starts (scenario, schedule, specimen box),
/// so that the file of a run that never finished still names its run.
pub const START_METADATA_NAME: &str = "hotfrac_start";
/// Name of the metadata record written once the packing is made (`specimen_box`), when the
/// file was started before it ([`McapStream::specimen`]): a run killed while it packs leaves a
/// file that names its run but has no box.
pub const SPECIMEN_METADATA_NAME: &str = "hotfrac_specimen";
/// Key of the physics records' names (JSON array) in the [`METADATA_NAME`] record.
pub const PHYSICS_KEY: &str = "physics";

/// Topic of the series of the physics record `name`.
pub fn physics_topic(name: &str) -> String {
    format!("/{name}")
}

/// Topic of the particle frames of the physics record `name`.
pub fn physics_particles_topic(name: &str) -> String {
    format!("/{name}_particles")
}

/// Topic of the cell frames (domain polygons) of the physics record `name`.
pub fn physics_cells_topic(name: &str) -> String {
    format!("/{name}_cells")
}

/// Topic of the frame infos (exact time and step) of the point clouds on `particles_topic`.
pub fn frame_info_topic(particles_topic: &str) -> String {
    format!("{particles_topic}_info")
}

/// Key of the clock (`"thermal"` or `"mechanical"`) of the physics record `name` in the
/// [`METADATA_NAME`] record.
pub fn physics_clock_key(name: &str) -> String {
    format!("{name}_clock")
}

/// Key of the stages (JSON array) of the physics record `name` in the [`METADATA_NAME`]
/// record.
pub fn physics_stages_key(name: &str) -> String {
    format!("{name}_stages")
}
/// Coordinate frame of every spatial message.
pub const FRAME_ID: &str = "specimen";

/// Standard base64 (RFC 4648) of the binary fields: padded on write, padding optional on read.
const B64: base64::engine::GeneralPurpose = base64::engine::GeneralPurpose::new(
    &base64::alphabet::STANDARD,
    base64::engine::GeneralPurposeConfig::new()
        .with_decode_padding_mode(base64::engine::DecodePaddingMode::Indifferent),
);

/// Write `run` to `path` as MCAP (atomically: the file appears complete or not at all).
pub fn write_run_mcap(path: &Path, run: &RunRecord) -> Result<(), IoError> {
    with_temp_path(path, |tmp| {
        let file = File::create(tmp).map_err(|e| IoError::os(tmp, "create temporary file", e))?;
        let stream = McapStream::new(path, BufWriter::new(file), run)?;
        let file = stream
            .finish(run)?
            .into_inner()
            .map_err(|e| IoError::os(tmp, "write temporary file", e.into_error()))?;
        file.sync_all()
            .map_err(|e| IoError::os(tmp, "flush temporary file", e))
    })
}

/// Read back a file written by [`write_run_mcap`] (or a finished [`McapStream`]).
pub fn read_run_mcap(path: &Path) -> Result<RunRecord, IoError> {
    let bytes = std::fs::read(path).map_err(|e| IoError::os(path, "read", e))?;
    Ok(decode_run(path, &bytes, false)?.run)
}

/// Read a run file that may be unfinished (an [`McapStream`] whose process was killed): the
/// record up to its last complete chunk, and whether the run finished (then it equals
/// [`read_run_mcap`]'s). An unfinished file's summary holds only the scenario name.
pub fn read_partial_run_mcap(path: &Path) -> Result<(RunRecord, bool), IoError> {
    let bytes = std::fs::read(path).map_err(|e| IoError::os(path, "read", e))?;
    let d = decode_run(path, &bytes, true)?;
    Ok((d.run, d.complete))
}

/// A human summary of a run file, for `hotfrac inspect RUN.mcap`: channels with schema names
/// and message counts, time span, particles in the last frame, cracks, schedule, and the key
/// numbers of the summary.
pub fn describe_mcap(path: &Path) -> Result<String, IoError> {
    let bytes = std::fs::read(path).map_err(|e| IoError::os(path, "read", e))?;
    let Decoded {
        run,
        channels,
        span_ns,
        complete,
    } = decode_run(path, &bytes, true)?;
    let mut out = String::new();
    // Writing to a String cannot fail: the `let _ =` below discard an always-Ok result.
    let _ = writeln!(out, "{}  (scenario {:?})", path.display(), run.scenario);
    if !complete {
        let _ = writeln!(
            out,
            "INCOMPLETE: the run did not finish (no summary); read up to the last complete chunk"
        );
    }
    let _ = writeln!(out, "channels:");
    for c in &channels {
        let _ = writeln!(
            out,
            "  {:<18} {:<22} {:>7} messages",
            c.topic, c.schema, c.messages
        );
    }
    match span_ns {
        Some((a, b)) => {
            let thermal: Vec<String> = run
                .physics
                .iter()
                .filter(|p| p.clock == RecordClock::Thermal)
                .map(|p| format!("/{}*", p.name))
                .collect();
            let clocks = if thermal.is_empty() {
                String::new()
            } else {
                format!(
                    " ({} on the thermal clock, the others on the mechanical one)",
                    thermal.join(", ")
                )
            };
            let _ = writeln!(out, "time span: {} s .. {} s{clocks}", fmt_ns(a), fmt_ns(b));
        }
        None => {
            let _ = writeln!(out, "time span: no messages");
        }
    }
    match run.frames.last() {
        Some(f) => {
            let _ = writeln!(
                out,
                "last frame: {} particles at t = {} s (step {}), fields: {}",
                f.x.len(),
                fmt_num(f.time_s),
                f.step,
                f.fields
                    .iter()
                    .map(|(n, _)| n.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
        None => {
            let _ = writeln!(out, "last frame: none");
        }
    }
    let count = |p: &dyn Fn(&CrackRow) -> bool| run.cracks.iter().filter(|c| p(c)).count();
    let _ = writeln!(
        out,
        "cracks: {} (tensile {}, shear {}, thermal {})",
        run.cracks.len(),
        count(&|c| c.mode == CrackMode::Tensile),
        count(&|c| c.mode == CrackMode::Shear),
        count(&|c| c.is_thermal())
    );
    let b = run.specimen_box;
    if b.iter().all(|v| v.is_finite()) {
        let _ = writeln!(
            out,
            "specimen box: [{}, {}] x [{}, {}] m",
            fmt_num(b[0]),
            fmt_num(b[2]),
            fmt_num(b[1]),
            fmt_num(b[3])
        );
    } else {
        let _ = writeln!(out, "specimen box: none yet (stopped while packing)");
    }
    for p in &run.physics {
        describe_physics(&mut out, p);
    }
    let _ = writeln!(out, "schedule:");
    for line in &run.schedule {
        let _ = writeln!(out, "  {line}");
    }
    if !complete {
        let _ = writeln!(out, "summary: none (the run did not finish)");
        return Ok(out);
    }
    let _ = writeln!(out, "summary:");
    for (key, value) in summary_lines(&run.summary) {
        let _ = writeln!(out, "  {key:<28} {value}");
    }
    Ok(out)
}

/// One physics record's part of [`describe_mcap`]: rows and clock span, frames, stages.
fn describe_physics(out: &mut String, t: &PhysicsRecord) {
    let name = &t.name;
    let times = t.series.column("time_s").unwrap_or_default();
    let span = match (times.first(), times.last()) {
        (Some(&a), Some(&b)) => {
            format!(
                ", {} clock {} .. {}",
                t.clock.name(),
                fmt_duration(a),
                fmt_duration(b)
            )
        }
        _ => String::new(),
    };
    let _ = if t.series.columns.is_empty() {
        writeln!(out, "{name}: no series ({} clock)", t.clock.name())
    } else {
        writeln!(
            out,
            "{name}: {} rows{span}; columns: {}",
            t.series.rows.len(),
            t.series.columns.join(", ")
        )
    };
    let frame_times: Vec<String> = t.frames.iter().map(|f| fmt_duration(f.time_s)).collect();
    let _ = match t.frames.last() {
        Some(f) => writeln!(
            out,
            "{name} frames: {} at t = {}; {} particles, fields: {}",
            t.frames.len(),
            frame_times.join(", "),
            f.x.len(),
            f.fields
                .iter()
                .map(|(n, _)| n.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        ),
        None => writeln!(out, "{name} frames: none"),
    };
    let _ = match (t.cells.first(), t.cells.last()) {
        (Some(a), Some(b)) => {
            let fields: Vec<String> = b
                .fields
                .iter()
                .map(|(n, v)| {
                    let (lo, hi) = v
                        .iter()
                        .filter(|v| v.is_finite())
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
                            (l.min(v), h.max(v))
                        });
                    if lo <= hi {
                        format!("{n} {} .. {}", fmt_num(lo), fmt_num(hi))
                    } else {
                        format!("{n} (no finite value)")
                    }
                })
                .collect();
            writeln!(
                out,
                "{name} cells ({}): {} frames, t = {} .. {}; last: {} polygons at step {}, {}",
                physics_cells_topic(name),
                t.cells.len(),
                fmt_duration(a.time_s),
                fmt_duration(b.time_s),
                b.len(),
                b.step,
                fields.join(", ")
            )
        }
        _ => Ok(()),
    };
    let _ = writeln!(out, "{name} stages:");
    if t.stages.is_empty() {
        let _ = writeln!(out, "  none");
    }
    for stage in &t.stages {
        let _ = writeln!(out, "  {}", stage_line(stage));
    }
}

/// One treatment stage on one line: name, duration, Fourier number, increments, mechanical
/// steps (with the worst increment and unconverged ones), heat steps and cracks.
fn stage_line(s: &TreatmentStageReport) -> String {
    let unconverged = if s.unconverged_increments > 0 {
        format!(", {} unconverged", s.unconverged_increments)
    } else {
        String::new()
    };
    format!(
        "{:<5} {}, Fourier {}, {} increments, {} mechanical steps (max {} per increment{unconverged}), \
         {} heat steps, {} cracks",
        s.name,
        fmt_duration(s.duration_s),
        fmt_num(s.fourier_number),
        s.increments,
        s.mechanical_steps,
        s.max_steps_per_increment,
        s.heat_steps,
        s.cracks
    )
}

/// A thermal-clock duration: exact seconds, and minutes or hours when that long.
fn fmt_duration(seconds: f64) -> String {
    let s = format!("{} s", fmt_num(seconds));
    if !seconds.is_finite() || seconds.abs() < 60.0 {
        s
    } else if seconds.abs() < 7200.0 {
        format!("{s} ({:.1} min)", seconds / 60.0)
    } else {
        format!("{s} ({:.2} h)", seconds / 3600.0)
    }
}

/// A number in plain notation when of moderate size, else in shortest exact scientific notation.
fn fmt_num(v: f64) -> String {
    if v == 0.0 || (1e-3..1e6).contains(&v.abs()) || !v.is_finite() {
        v.to_string()
    } else {
        format!("{v:e}")
    }
}

/// Nanoseconds as exact decimal seconds.
fn fmt_ns(ns: u64) -> String {
    format!("{}.{:09}", ns / 1_000_000_000, ns % 1_000_000_000)
}

/// The key numbers of the summary as `(name, value)` text, in the struct's order, skipping
/// quantities that do not apply (`None`).
fn summary_lines(s: &Summary) -> Vec<(&'static str, String)> {
    let opt = |v: Option<f64>| v.map(fmt_num);
    let num = |v: f64| Some(fmt_num(v));
    let lines = [
        ("test", Some(s.test.clone())),
        ("seed", Some(s.seed.to_string())),
        ("particles", Some(s.particles.to_string())),
        ("bonds", Some(s.bonds.to_string())),
        ("steps", Some(s.steps.to_string())),
        ("dt_s", num(s.dt_s)),
        ("dt_stable_s", num(s.dt_stable_s)),
        ("simulated_time_s", num(s.simulated_time_s)),
        ("wall_seconds", num(s.wall_seconds)),
        (
            "particle_steps_per_second",
            Some(format!("{:.4e}", s.particle_steps_per_second)),
        ),
        ("threads", Some(s.threads.to_string())),
        ("youngs_modulus_gpa", opt(s.youngs_modulus_gpa)),
        ("poisson_ratio", opt(s.poisson_ratio)),
        ("peak_stress_mpa", opt(s.peak_stress_mpa)),
        ("residual_stress_mpa", opt(s.residual_stress_mpa)),
        ("confining_stress_mpa", opt(s.confining_stress_mpa)),
        ("tensile_strength_mpa", opt(s.tensile_strength_mpa)),
        ("peak_strain", opt(s.peak_strain)),
        ("cracks_tensile", Some(s.cracks_tensile.to_string())),
        ("cracks_shear", Some(s.cracks_shear.to_string())),
        (
            "mean_dn_over_omega_at_peak",
            opt(s.mean_dn_over_omega_at_peak),
        ),
        (
            "energy_balance_error",
            Some(s.energy_balance_error.to_string()),
        ),
        ("stop_reason", Some(s.stop_reason.clone())),
        (
            "thermal_cracks",
            (s.thermal_cracks > 0 || s.treatment_temperature_c.is_some())
                .then(|| s.thermal_cracks.to_string()),
        ),
        ("conductivity_w_mk", opt(s.conductivity_w_mk)),
        ("heat_balance_error", opt(s.heat_balance_error)),
        ("treatment_temperature_c", opt(s.treatment_temperature_c)),
        ("treatment_rate_c_per_min", opt(s.treatment_rate_c_per_min)),
        ("breakdown_pressure_mpa", opt(s.breakdown_pressure_mpa)),
        (
            "peak_borehole_pressure_mpa",
            opt(s.peak_borehole_pressure_mpa),
        ),
        ("injected_volume_m3", opt(s.injected_volume_m3)),
        ("fluid_balance_error", opt(s.fluid_balance_error)),
        (
            "hydraulic_conductivity_m_s",
            opt(s.hydraulic_conductivity_m_s),
        ),
        (
            "steady_flow_in_out_m3_s",
            s.steady_flow_in_out_m3_s
                .map(|[a, b]| format!("{} in, {} out", fmt_num(a), fmt_num(b))),
        ),
        (
            "hydraulic_cracks",
            (s.hydraulic_cracks > 0 || s.fluid_balance_error.is_some())
                .then(|| s.hydraulic_cracks.to_string()),
        ),
    ];
    lines
        .into_iter()
        .filter_map(|(k, v)| Some((k, v?)))
        .collect()
}

// ---------------------------------------------------------------------------------------------
// Message types: the official Foxglove messages (`foxglove::messages`, protobuf) and the
// hotfrac JSON messages

use foxglove::messages as fg;

/// Foxglove's `PackedElementField` numeric type code of FLOAT64.
const FLOAT64: i32 = fg::packed_element_field::NumericType::Float64 as i32;

/// The Foxglove timestamp of `ns` nanoseconds (seconds saturate at `u32::MAX`).
fn timestamp(ns: u64) -> fg::Timestamp {
    fg::Timestamp::new_checked(
        u32::try_from(ns / 1_000_000_000).unwrap_or(u32::MAX),
        (ns % 1_000_000_000) as u32,
    )
    .unwrap_or(fg::Timestamp::MAX)
}

/// The identity pose.
fn identity() -> fg::Pose {
    fg::Pose {
        position: Some(fg::Vector3 {
            x: 0.0,
            y: 0.0,
            z: 0.0,
        }),
        orientation: Some(fg::Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }),
    }
}

/// A point in the specimen's plane.
fn point(x: f64, y: f64) -> fg::Point3 {
    fg::Point3 { x, y, z: 0.0 }
}

/// The `<particles topic>_info` message written just before each point cloud: the frame's
/// exact time and step (a point cloud's timestamp holds whole nanoseconds, and no step).
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq)]
struct FrameInfo {
    time_s: f64,
    step: u64,
}

/// The `/cracks` message as read.
#[derive(Deserialize)]
struct Cracks {
    cracks: Vec<CrackRow>,
}

/// The `/cracks` message as written.
#[derive(Serialize)]
struct CracksRef<'a> {
    cracks: &'a [CrackRow],
}

/// Key of a cell frame's exact time in its entity's metadata.
const CELL_TIME_KEY: &str = "time_s";
/// Key of a cell frame's step in its entity's metadata.
const CELL_STEP_KEY: &str = "step";
/// Key in a cell frame's entity metadata present (value `"true"`) when the frame has no
/// offsets at all (a frame of no polygon may have none, or the single 0).
const CELL_NO_OFFSETS_KEY: &str = "no_offsets";
/// Prefix of the keys of a cell frame's fields in its entity's metadata: `field.<name>`, the
/// value the field's values as base64 little-endian FLOAT64 (exact, non-finite ones included).
const CELL_FIELD_PREFIX: &str = "field.";

/// One metadata entry.
fn kv(key: &str, value: String) -> fg::KeyValuePair {
    fg::KeyValuePair {
        key: key.to_string(),
        value,
    }
}

/// The Foxglove colour of an RGB triple.
fn color(c: style::Rgb) -> fg::Color {
    fg::Color {
        r: f64::from(c.0) / 255.0,
        g: f64::from(c.1) / 255.0,
        b: f64::from(c.2) / 255.0,
        a: 1.0,
    }
}

/// A line primitive through `points` (identity pose, width in pixels).
fn line(
    kind: fg::line_primitive::Type,
    thickness: f64,
    points: Vec<fg::Point3>,
    c: style::Rgb,
) -> fg::LinePrimitive {
    fg::LinePrimitive {
        r#type: kind as i32,
        pose: Some(identity()),
        thickness,
        scale_invariant: true,
        points,
        color: Some(color(c)),
        colors: Vec::new(),
        indices: Vec::new(),
    }
}

/// A scene of one entity `id` at `ns` holding `lines` and `metadata`.
fn scene(
    id: String,
    ns: u64,
    lines: Vec<fg::LinePrimitive>,
    metadata: Vec<fg::KeyValuePair>,
) -> fg::SceneUpdate {
    fg::SceneUpdate {
        deletions: Vec::new(),
        entities: vec![fg::SceneEntity {
            timestamp: Some(timestamp(ns)),
            frame_id: FRAME_ID.to_string(),
            id,
            lifetime: None,
            frame_locked: false,
            metadata,
            lines,
            ..Default::default()
        }],
    }
}

/// The protobuf bytes of a Foxglove message.
fn encode<T: prost::Message>(m: &T) -> Vec<u8> {
    m.encode_to_vec()
}

// ---------------------------------------------------------------------------------------------
// Writing

/// Nanoseconds of a simulated time (negative or non-finite times map to 0).
fn time_ns(time_s: f64) -> u64 {
    if time_s.is_finite() && time_s > 0.0 {
        // `as` saturates at u64::MAX, which is fine for absurd times.
        (time_s * 1e9).round() as u64
    } else {
        0
    }
}

/// The MCAP channels of one file, with their per-channel sequence counters.
struct Channels<W: Write + Seek> {
    writer: ::mcap::Writer<W>,
    sequences: BTreeMap<u16, u32>,
}

impl<W: Write + Seek> Channels<W> {
    /// Register a jsonschema/json channel.
    fn add(
        &mut self,
        topic: &str,
        schema_name: &str,
        schema: &Value,
        metadata: BTreeMap<String, String>,
    ) -> ::mcap::McapResult<u16> {
        let schema_id =
            self.writer
                .add_schema(schema_name, "jsonschema", schema.to_string().as_bytes())?;
        self.writer.add_channel(schema_id, topic, "json", &metadata)
    }

    /// Register a channel of the official Foxglove message `T` (its protobuf schema, a
    /// `FileDescriptorSet`, from the `foxglove` crate).
    fn add_foxglove<T: foxglove::Encode>(
        &mut self,
        topic: &str,
        metadata: BTreeMap<String, String>,
    ) -> ::mcap::McapResult<u16> {
        let schema = T::get_schema().expect("every Foxglove message type has a schema");
        let schema_id = self
            .writer
            .add_schema(&schema.name, &schema.encoding, &schema.data)?;
        self.writer
            .add_channel(schema_id, topic, &T::get_message_encoding(), &metadata)
    }

    /// Write one message.
    fn write(&mut self, channel_id: u16, log_time: u64, data: &[u8]) -> ::mcap::McapResult<()> {
        let seq = self.sequences.entry(channel_id).or_insert(0);
        *seq += 1;
        let header = MessageHeader {
            channel_id,
            sequence: *seq,
            log_time,
            publish_time: log_time,
        };
        self.writer.write_to_known_channel(&header, data)
    }
}

/// Which record a topic belongs to: `None` the run itself, `Some(name)` a physics record.
type PartKey = Option<String>;

/// The key of a part.
fn part_key(part: RecordPart<'_>) -> PartKey {
    match part {
        RecordPart::Run => None,
        RecordPart::Physics { name, .. } => Some(name.to_string()),
    }
}

/// The part of the run a physics record is.
fn physics_part(p: &PhysicsRecord) -> RecordPart<'_> {
    RecordPart::Physics {
        name: &p.name,
        clock: p.clock,
    }
}

/// What a part's series and frames are called in errors (`"series"`, `"thermal frame"`).
fn what(part: RecordPart<'_>, thing: &str) -> String {
    match part {
        RecordPart::Run => thing.to_string(),
        RecordPart::Physics { name, .. } => format!("{name} {thing}"),
    }
}

/// The key under which a frame counts as written: its step and the bits of its time (the
/// frames of a record have distinct keys; the heat's frames may share a mechanical step).
fn frame_key(f: &ParticleFrame) -> (u64, u64) {
    (f.step, f.time_s.to_bits())
}

/// `run.mcap` written as the run goes ([`RunRecord`] parts as they are recorded): every
/// message goes into the current chunk of an [`::mcap::Writer`]; [`McapStream::flush`] closes
/// the chunk and flushes the file, so a process killed afterwards leaves a file that
/// [`describe_mcap`] and the official MCAP readers read up to the last complete chunk.
///
/// [`McapStream::new`] writes a [`START_METADATA_NAME`] metadata record (scenario, schedule,
/// specimen box) and everything already in the record it is given; [`McapStream::finish`]
/// writes what the finished record holds beyond what was streamed (the rows and frames not yet
/// written, the peak and end frames, the cracks and their scene), then the [`METADATA_NAME`]
/// record that marks a complete run, and the MCAP summary. [`write_run_mcap`] is `new` with
/// the whole record followed by `finish`, so a streamed file and one written at the end hold
/// the same record.
pub struct McapStream<W: Write + Seek> {
    path: PathBuf,
    ch: Channels<W>,
    /// Topic → (channel, the part that owns it).
    topics: BTreeMap<String, (u16, PartKey)>,
    /// Rows written per part's series.
    rows: BTreeMap<PartKey, usize>,
    /// Frames written per part.
    frames: BTreeMap<PartKey, BTreeSet<(u64, u64)>>,
    /// Cell frames written per physics record.
    cells: BTreeMap<String, usize>,
    /// Log time of the run's frames by step (the cells of the same step are logged at it).
    frame_times: BTreeMap<u64, u64>,
    /// Latest log time of the run's rows and frames so far.
    end_ns: u64,
}

impl<W: Write + Seek> McapStream<W> {
    /// Start a file on `writer` (`path` names it in errors) with everything `start` holds
    /// (possibly nothing but the scenario's name, schedule and specimen box).
    pub fn new(path: &Path, writer: W, start: &RunRecord) -> Result<Self, IoError> {
        let mcap_err = |e| IoError::mcap(path, e);
        let writer = ::mcap::WriteOptions::new()
            .library(concat!("hotfrac-io ", env!("CARGO_PKG_VERSION")))
            .create(writer)
            .map_err(mcap_err)?;
        let mut s = Self {
            path: path.to_path_buf(),
            ch: Channels {
                writer,
                sequences: BTreeMap::new(),
            },
            topics: BTreeMap::new(),
            rows: BTreeMap::new(),
            frames: BTreeMap::new(),
            cells: BTreeMap::new(),
            frame_times: BTreeMap::new(),
            end_ns: 0,
        };
        let mut metadata = Metadata {
            name: START_METADATA_NAME.to_string(),
            metadata: BTreeMap::from([
                ("scenario".to_string(), start.scenario.clone()),
                ("schedule".to_string(), start.schedule.join("\n")),
            ]),
        };
        // A file started before the packing has no box yet (non-finite): `specimen` adds it.
        if start.specimen_box.iter().all(|v| v.is_finite()) {
            let specimen_box =
                serde_json::to_string(&start.specimen_box).map_err(|e| IoError::json(path, e))?;
            metadata
                .metadata
                .insert("specimen_box".to_string(), specimen_box);
        }
        s.ch.writer.write_metadata(&metadata).map_err(mcap_err)?;
        s.write_record(start, false)?;
        Ok(s)
    }

    /// The specimen box `[xmin, ymin, xmax, ymax]` (m) of a file started before its packing
    /// was made: a [`SPECIMEN_METADATA_NAME`] metadata record.
    pub fn specimen(&mut self, specimen_box: [f64; 4]) -> Result<(), IoError> {
        let b = serde_json::to_string(&specimen_box).map_err(|e| self.json_err(e))?;
        let metadata = Metadata {
            name: SPECIMEN_METADATA_NAME.to_string(),
            metadata: BTreeMap::from([("specimen_box".to_string(), b)]),
        };
        self.ch
            .writer
            .write_metadata(&metadata)
            .map_err(|e| self.mcap_err(e))
    }

    fn mcap_err(&self, e: ::mcap::McapError) -> IoError {
        IoError::mcap(&self.path, e)
    }

    fn json_err(&self, e: serde_json::Error) -> IoError {
        IoError::json(&self.path, e)
    }

    /// The channel of `topic`, registered by `register` if new; refused if another part owns
    /// it.
    fn channel(
        &mut self,
        topic: &str,
        owner: PartKey,
        register: impl FnOnce(&mut Channels<W>) -> ::mcap::McapResult<u16>,
    ) -> Result<u16, IoError> {
        if let Some((id, o)) = self.topics.get(topic) {
            if *o == owner {
                return Ok(*id);
            }
            return Err(IoError::format(
                &self.path,
                format!("topic {topic} belongs to two records ({o:?} and {owner:?})"),
            ));
        }
        let id = register(&mut self.ch).map_err(|e| self.mcap_err(e))?;
        self.topics.insert(topic.to_string(), (id, owner));
        Ok(id)
    }

    /// The metadata of a physics record's channel: its name and clock.
    fn physics_meta(part: RecordPart<'_>) -> BTreeMap<String, String> {
        match part {
            RecordPart::Run => BTreeMap::new(),
            RecordPart::Physics { name, clock } => BTreeMap::from([
                (PHYSICS_KEY.to_string(), name.to_string()),
                ("clock".to_string(), clock.name().to_string()),
            ]),
        }
    }

    /// The series channel of `part` (its columns from `series`).
    fn series_channel(
        &mut self,
        part: RecordPart<'_>,
        series: &ScalarSeries,
    ) -> Result<u16, IoError> {
        let topic = match part {
            RecordPart::Run => SCALARS_TOPIC.to_string(),
            RecordPart::Physics { name, .. } => {
                check_physics_name(&self.path, name)?;
                physics_topic(name)
            }
        };
        if let Some((id, _)) = self.topics.get(&topic) {
            if self.topics[&topic].1 == part_key(part) {
                return Ok(*id);
            }
        }
        let what = what(part, "series");
        for (k, c) in series.columns.iter().enumerate() {
            if series.columns[..k].contains(c) {
                return Err(IoError::format(
                    &self.path,
                    format!("{what} column {c:?} appears twice"),
                ));
            }
        }
        let mut meta = series_metadata(&self.path, series)?;
        meta.extend(Self::physics_meta(part));
        let (schema_name, schema) = match part {
            RecordPart::Run => (
                "hotfrac.Scalars",
                scalars_schema(
                    series,
                    "hotfrac.Scalars",
                    "One row of the run's scalar time series (null where a value is not finite)",
                ),
            ),
            RecordPart::Physics { name, clock } => (
                "hotfrac.Physics",
                scalars_schema(
                    series,
                    "hotfrac.Physics",
                    &format!(
                        "One row of the {name} record, on the {} clock (null where a value is \
                         not finite)",
                        clock.name()
                    ),
                ),
            ),
        };
        self.channel(&topic, part_key(part), |ch| {
            ch.add(&topic, schema_name, &schema, meta)
        })
    }

    /// The particles channel of `part` and its frame-info channel: `(info, particles)`.
    fn particles_channel(&mut self, part: RecordPart<'_>) -> Result<(u16, u16), IoError> {
        let topic = match part {
            RecordPart::Run => PARTICLES_TOPIC.to_string(),
            RecordPart::Physics { name, .. } => {
                check_physics_name(&self.path, name)?;
                physics_particles_topic(name)
            }
        };
        let meta = Self::physics_meta(part);
        let info = frame_info_topic(&topic);
        let info_meta = meta.clone();
        let info_id = self.channel(&info, part_key(part), |ch| {
            ch.add(&info, "hotfrac.FrameInfo", &frame_info_schema(), info_meta)
        })?;
        let id = self.channel(&topic, part_key(part), |ch| {
            ch.add_foxglove::<fg::PointCloud>(&topic, meta)
        })?;
        Ok((info_id, id))
    }

    /// Write row `k` of `series` of `part`.
    fn write_row(
        &mut self,
        part: RecordPart<'_>,
        series: &ScalarSeries,
        k: usize,
    ) -> Result<(), IoError> {
        let id = self.series_channel(part, series)?;
        let row = &series.rows[k];
        if row.len() != series.columns.len() || row.is_empty() {
            return Err(IoError::format(
                &self.path,
                format!(
                    "{} row {k} has {} values but there are {} columns",
                    what(part, "series"),
                    row.len(),
                    series.columns.len()
                ),
            ));
        }
        let data =
            serde_json::to_vec(&scalar_row(&series.columns, row)).map_err(|e| self.json_err(e))?;
        let t = time_ns(row[0]);
        self.ch.write(id, t, &data).map_err(|e| self.mcap_err(e))?;
        let n = self.rows.entry(part_key(part)).or_default();
        *n = (*n).max(k + 1);
        if part == RecordPart::Run {
            self.end_ns = self.end_ns.max(t);
        }
        Ok(())
    }

    /// A row was appended to `series` of `part`: write its last row (unless written).
    pub fn row(&mut self, part: RecordPart<'_>, series: &ScalarSeries) -> Result<(), IoError> {
        let Some(k) = series.rows.len().checked_sub(1) else {
            return Ok(());
        };
        if self.rows.get(&part_key(part)).copied().unwrap_or(0) > k {
            return Ok(());
        }
        self.write_row(part, series, k)
    }

    /// A particle frame of `part` (unless a frame of the same step and time was written).
    pub fn frame(&mut self, part: RecordPart<'_>, frame: &ParticleFrame) -> Result<(), IoError> {
        let key = part_key(part);
        if self
            .frames
            .get(&key)
            .is_some_and(|s| s.contains(&frame_key(frame)))
        {
            return Ok(());
        }
        let cloud = point_cloud(&self.path, frame, &what(part, "frame"))?;
        let (info_id, id) = self.particles_channel(part)?;
        let info = FrameInfo {
            time_s: frame.time_s,
            step: frame.step,
        };
        let info = serde_json::to_vec(&info).map_err(|e| self.json_err(e))?;
        let t = time_ns(frame.time_s);
        // The info first: a file cut between the two leaves an info without its cloud.
        self.ch
            .write(info_id, t, &info)
            .map_err(|e| self.mcap_err(e))?;
        self.ch
            .write(id, t, &encode(&cloud))
            .map_err(|e| self.mcap_err(e))?;
        self.frames.entry(key).or_default().insert(frame_key(frame));
        if part == RecordPart::Run {
            self.frame_times.entry(frame.step).or_insert(t);
            self.end_ns = self.end_ns.max(t);
        }
        Ok(())
    }

    /// A cell frame of the physics record `part` (the run itself has none: ignored).
    pub fn cells(&mut self, part: RecordPart<'_>, cells: &CellFrame) -> Result<(), IoError> {
        let RecordPart::Physics { name, clock } = part else {
            return Ok(());
        };
        check_physics_name(&self.path, name)?;
        // Each frame coloured on its own pressure range (the stream cannot know the later
        // ones; the fluid map PNG does the same).
        let range = crate::plot::pressure_range(std::iter::once(cells));
        let scene = cell_scene(&self.path, name, cells, range)?;
        let topic = physics_cells_topic(name);
        let meta = Self::physics_meta(part);
        let id = self.channel(&topic, part_key(part), |ch| {
            ch.add_foxglove::<fg::SceneUpdate>(&topic, meta)
        })?;
        let t = match self.frame_times.get(&cells.step) {
            Some(&t) if clock == RecordClock::Mechanical => t,
            _ => time_ns(cells.time_s),
        };
        self.ch
            .write(id, t, &encode(&scene))
            .map_err(|e| self.mcap_err(e))?;
        *self.cells.entry(name.to_string()).or_default() += 1;
        Ok(())
    }

    /// The cracks so far: a `/cracks` message at the latest time of the run so far.
    pub fn cracks(&mut self, cracks: &[CrackRow]) -> Result<(), IoError> {
        let id = self.cracks_channel()?;
        let data = serde_json::to_vec(&CracksRef { cracks }).map_err(|e| self.json_err(e))?;
        let t = self.end_ns;
        self.ch.write(id, t, &data).map_err(|e| self.mcap_err(e))
    }

    fn cracks_channel(&mut self) -> Result<u16, IoError> {
        self.channel(CRACKS_TOPIC, None, |ch| {
            ch.add(
                CRACKS_TOPIC,
                "hotfrac.Cracks",
                &cracks_schema(),
                BTreeMap::new(),
            )
        })
    }

    /// Close the current chunk and flush the file: everything written so far is readable
    /// even if the process dies now.
    pub fn flush(&mut self) -> Result<(), IoError> {
        self.ch.writer.flush().map_err(|e| self.mcap_err(e))
    }

    /// Write what `run` holds beyond what is in the file: physics records first (a treatment
    /// comes before loading), each series interleaved with its frames in time order (a row
    /// before a frame of the same time), then its cells; then the run's series and frames.
    /// `finishing`: register the series channels even without columns or rows.
    fn write_record(&mut self, run: &RunRecord, finishing: bool) -> Result<(), IoError> {
        check_physics_names(&self.path, run)?;
        for f in &run.frames {
            self.frame_times.entry(f.step).or_insert(time_ns(f.time_s));
        }
        if finishing || !run.series.columns.is_empty() {
            self.series_channel(RecordPart::Run, &run.series)?;
        }
        self.particles_channel(RecordPart::Run)?;
        self.cracks_channel()?;
        for p in &run.physics {
            let part = physics_part(p);
            if !p.series.columns.is_empty() {
                self.series_channel(part, &p.series)?;
            }
            self.write_interleaved(part, &p.series, &p.frames)?;
            let done = self.cells.get(&p.name).copied().unwrap_or(0);
            for c in p.cells.iter().skip(done) {
                self.cells(part, c)?;
            }
        }
        self.write_interleaved(RecordPart::Run, &run.series, &run.frames)
    }

    /// The rows of `series` and the `frames` of `part` not yet written, in time order.
    fn write_interleaved(
        &mut self,
        part: RecordPart<'_>,
        series: &ScalarSeries,
        frames: &[ParticleFrame],
    ) -> Result<(), IoError> {
        let key = part_key(part);
        let mut r = self.rows.get(&key).copied().unwrap_or(0);
        let written = self.frames.get(&key).cloned().unwrap_or_default();
        let frames: Vec<&ParticleFrame> = frames
            .iter()
            .filter(|f| !written.contains(&frame_key(f)))
            .collect();
        let mut f = 0;
        while r < series.rows.len() || f < frames.len() {
            let row_t = series
                .rows
                .get(r)
                .map(|row| time_ns(row.first().copied().unwrap_or(0.0)));
            let frame_t = frames.get(f).map(|c| time_ns(c.time_s));
            if row_t.is_some() && (frame_t.is_none() || row_t <= frame_t) {
                self.write_row(part, series, r)?;
                r += 1;
            } else {
                self.frame(part, frames[f])?;
                f += 1;
            }
        }
        Ok(())
    }

    /// Write what the finished `run` holds beyond what was streamed, its cracks, the crack
    /// scene and the [`METADATA_NAME`] record, and close the file; the writer back.
    pub fn finish(mut self, run: &RunRecord) -> Result<W, IoError> {
        self.write_record(run, true)?;
        let end_ns = run
            .series
            .rows
            .last()
            .map(|row| time_ns(row[0]))
            .into_iter()
            .chain(run.frames.last().map(|f| time_ns(f.time_s)))
            .max()
            .unwrap_or(0);
        let id = self.cracks_channel()?;
        let data = serde_json::to_vec(&CracksRef {
            cracks: &run.cracks,
        })
        .map_err(|e| self.json_err(e))?;
        self.ch
            .write(id, end_ns, &data)
            .map_err(|e| self.mcap_err(e))?;
        if let Some(frame) = run.frames.last() {
            let scene = self.channel(CRACKS_SCENE_TOPIC, None, |ch| {
                ch.add_foxglove::<fg::SceneUpdate>(CRACKS_SCENE_TOPIC, BTreeMap::new())
            })?;
            let data = encode(&crack_scene(frame, &run.cracks, end_ns));
            self.ch
                .write(scene, end_ns, &data)
                .map_err(|e| self.mcap_err(e))?;
        }
        let json = |v: Result<String, serde_json::Error>| v.map_err(|e| self.json_err(e));
        let mut entries = BTreeMap::from([
            ("scenario".to_string(), run.scenario.clone()),
            ("schedule".to_string(), run.schedule.join("\n")),
            (
                "summary".to_string(),
                json(serde_json::to_string(&run.summary))?,
            ),
            (
                "specimen_box".to_string(),
                json(serde_json::to_string(&run.specimen_box))?,
            ),
        ]);
        let names: Vec<&str> = run.physics.iter().map(|p| p.name.as_str()).collect();
        entries.insert(
            PHYSICS_KEY.to_string(),
            json(serde_json::to_string(&names))?,
        );
        for p in &run.physics {
            entries.insert(
                physics_stages_key(&p.name),
                json(serde_json::to_string(&p.stages))?,
            );
            entries.insert(physics_clock_key(&p.name), p.clock.name().to_string());
        }
        let metadata = Metadata {
            name: METADATA_NAME.to_string(),
            metadata: entries,
        };
        self.ch
            .writer
            .write_metadata(&metadata)
            .map_err(|e| self.mcap_err(e))?;
        self.ch.writer.finish().map_err(|e| self.mcap_err(e))?;
        Ok(self.ch.writer.into_inner())
    }
}

/// A physics record's name must be a lower-case identifier whose topics are not the run's.
fn check_physics_name(path: &Path, name: &str) -> Result<(), IoError> {
    let topics = physics_topics_of(name);
    let particles_info = frame_info_topic(PARTICLES_TOPIC);
    let reserved = [
        SCALARS_TOPIC,
        PARTICLES_TOPIC,
        particles_info.as_str(),
        CRACKS_TOPIC,
        CRACKS_SCENE_TOPIC,
    ];
    if name.is_empty()
        || !name
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
        || topics.iter().any(|t| reserved.contains(&t.as_str()))
    {
        return Err(bad_physics_name(path, name));
    }
    Ok(())
}

/// Every topic of the physics record `name`.
fn physics_topics_of(name: &str) -> [String; 4] {
    [
        physics_topic(name),
        physics_particles_topic(name),
        frame_info_topic(&physics_particles_topic(name)),
        physics_cells_topic(name),
    ]
}

fn bad_physics_name(path: &Path, name: &str) -> IoError {
    IoError::format(
        path,
        format!(
            "physics record name {name:?}: a unique lower-case identifier (a-z, 0-9, _) \
             other than scalars, particles, particles_info, cracks, cracks_scene is needed, \
             whose topics (/<name>, /<name>_particles, /<name>_particles_info, /<name>_cells) \
             are no other \
             record's"
        ),
    )
}

/// Every physics record of `run` has a good name, no two the same, no topic of one another's.
fn check_physics_names(path: &Path, run: &RunRecord) -> Result<(), IoError> {
    let topics_of = physics_topics_of;
    for p in &run.physics {
        check_physics_name(path, &p.name)?;
        let mine = topics_of(&p.name);
        let clash = run
            .physics
            .iter()
            .filter(|q| q.name != p.name)
            .any(|q| topics_of(&q.name).iter().any(|t| mine.contains(t)));
        if clash || run.physics.iter().filter(|q| q.name == p.name).count() > 1 {
            return Err(bad_physics_name(path, &p.name));
        }
    }
    Ok(())
}

/// The channel metadata of a series topic: `columns` and `units` as JSON arrays.
fn series_metadata(
    path: &Path,
    series: &ScalarSeries,
) -> Result<BTreeMap<String, String>, IoError> {
    let to_json_array = |v: &[String]| serde_json::to_string(v).map_err(|e| IoError::json(path, e));
    Ok(BTreeMap::from([
        ("columns".to_string(), to_json_array(&series.columns)?),
        ("units".to_string(), to_json_array(&series.units)?),
    ]))
}
/// One series row as a JSON object (non-finite values become `null`).
fn scalar_row(columns: &[String], row: &[f64]) -> Value {
    let map: Map<String, Value> = columns
        .iter()
        .zip(row)
        .map(|(c, &v)| (c.clone(), json!(v)))
        .collect();
    Value::Object(map)
}

/// The Foxglove point cloud of one frame; `what` names the frame in errors (`"frame"`,
/// `"thermal frame"`).
fn point_cloud(path: &Path, frame: &ParticleFrame, what: &str) -> Result<fg::PointCloud, IoError> {
    let n = frame.x.len();
    let mut columns: Vec<(&str, &[f64])> = vec![("x", &frame.x), ("y", &frame.y), ("z", &[])];
    columns.push(("radius", &frame.radius));
    for (name, values) in &frame.fields {
        if columns.iter().any(|(c, _)| c == name) {
            return Err(IoError::format(
                path,
                format!(
                    "{what} at step {}: field name {name:?} is used twice",
                    frame.step
                ),
            ));
        }
        columns.push((name, values));
    }
    for (name, values) in &columns {
        if *name != "z" && values.len() != n {
            return Err(IoError::format(
                path,
                format!(
                    "{what} at step {}: field {name:?} has {} values for {n} particles",
                    frame.step,
                    values.len()
                ),
            ));
        }
    }
    let stride = 8 * columns.len();
    let mut data = Vec::with_capacity(stride * n);
    for p in 0..n {
        for (_, values) in &columns {
            data.extend_from_slice(&values.get(p).copied().unwrap_or(0.0).to_le_bytes());
        }
    }
    let fields = columns
        .iter()
        .enumerate()
        .map(|(k, (name, _))| fg::PackedElementField {
            name: name.to_string(),
            offset: 8 * k as u32,
            r#type: FLOAT64,
        })
        .collect();
    Ok(fg::PointCloud {
        timestamp: Some(timestamp(time_ns(frame.time_s))),
        frame_id: FRAME_ID.to_string(),
        pose: Some(identity()),
        point_stride: stride as u32,
        fields,
        data: data.into(),
    })
}

/// The crack scene: one line per crack with a geometry in `frame`.
fn crack_scene(frame: &ParticleFrame, cracks: &[CrackRow], end_ns: u64) -> fg::SceneUpdate {
    let max_width = style::max_width(cracks);
    let lines: Vec<fg::LinePrimitive> = cracks
        .iter()
        .filter_map(|c| {
            let [a, b] = style::crack_segment(frame, c)?;
            Some(line(
                fg::line_primitive::Type::LineStrip,
                3.0,
                vec![point(a.0, a.1), point(b.0, b.1)],
                style::crack_colour(c, max_width),
            ))
        })
        .collect();
    scene("cracks".to_string(), end_ns, lines, Vec::new())
}

/// The scene of one cell frame of the physics record `name`: one entity, a `LINE_LOOP` per
/// polygon coloured by pressure on `range` (MPa), dry ones light grey; the entity's metadata
/// keep the frame exact (its time, step and fields). Refuses offsets that do not match the
/// vertices, fields that do not match the polygons and non-finite vertices.
fn cell_scene(
    path: &Path,
    name: &str,
    cells: &CellFrame,
    range: Option<(f64, f64)>,
) -> Result<fg::SceneUpdate, IoError> {
    let what = |m: String| IoError::format(path, format!("{name} cells: {m}"));
    let polygons = crate::plot::cell_polygons(cells).map_err(what)?;
    for (field, values) in &cells.fields {
        if values.len() != polygons.len() {
            return Err(what(format!(
                "at step {}: field {field:?} has {} values for {} polygons",
                cells.step,
                values.len(),
                polygons.len()
            )));
        }
    }
    if let Some(k) =
        (0..cells.x.len()).find(|&k| !(cells.x[k].is_finite() && cells.y[k].is_finite()))
    {
        return Err(what(format!(
            "at step {}: vertex {k} is not finite",
            cells.step
        )));
    }
    let lines: Vec<fg::LinePrimitive> = polygons
        .iter()
        .enumerate()
        .map(|(k, poly)| {
            line(
                fg::line_primitive::Type::LineLoop,
                1.5,
                poly.iter().map(|&(x, y)| point(x, y)).collect(),
                crate::plot::cell_colour(cells, k, range),
            )
        })
        .collect();
    // Rust's shortest representation of an f64 reads back to the same bits.
    let mut metadata = vec![
        kv(CELL_TIME_KEY, cells.time_s.to_string()),
        kv(CELL_STEP_KEY, cells.step.to_string()),
    ];
    if cells.offsets.is_empty() {
        metadata.push(kv(CELL_NO_OFFSETS_KEY, "true".to_string()));
    }
    for (n, values) in &cells.fields {
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        metadata.push(kv(&format!("{CELL_FIELD_PREFIX}{n}"), B64.encode(&bytes)));
    }
    Ok(scene(
        format!("{name}_cells"),
        time_ns(cells.time_s),
        lines,
        metadata,
    ))
}

/// A `/<name>_cells` message back to its cell frame.
fn parse_cell_scene(data: &[u8]) -> Result<CellFrame, String> {
    let scene = <fg::SceneUpdate as prost::Message>::decode(data)
        .map_err(|e| format!("not a protobuf foxglove.SceneUpdate: {e}"))?;
    let [entity] = scene.entities.as_slice() else {
        return Err(format!(
            "{} scene entities (one expected)",
            scene.entities.len()
        ));
    };
    let meta = |k: &str| {
        entity
            .metadata
            .iter()
            .find(|m| m.key == k)
            .map(|m| m.value.as_str())
    };
    let number = |k: &str| meta(k).ok_or_else(|| format!("no metadata {k:?}"));
    let time_s: f64 = number(CELL_TIME_KEY)?
        .parse()
        .map_err(|e| format!("metadata {CELL_TIME_KEY:?}: {e}"))?;
    let step: u64 = number(CELL_STEP_KEY)?
        .parse()
        .map_err(|e| format!("metadata {CELL_STEP_KEY:?}: {e}"))?;
    let mut c = CellFrame {
        time_s,
        step,
        offsets: if meta(CELL_NO_OFFSETS_KEY) == Some("true") {
            vec![]
        } else {
            vec![0]
        },
        ..CellFrame::default()
    };
    for line in &entity.lines {
        for p in &line.points {
            c.x.push(p.x);
            c.y.push(p.y);
        }
        c.offsets.push(c.x.len() as u32);
    }
    for m in &entity.metadata {
        let Some(name) = m.key.strip_prefix(CELL_FIELD_PREFIX) else {
            continue;
        };
        let bytes = B64
            .decode(&m.value)
            .map_err(|e| format!("field {name:?} is not valid base64: {e}"))?;
        if bytes.len() % 8 != 0 {
            return Err(format!("field {name:?} is not FLOAT64 data"));
        }
        let values = bytes
            .chunks_exact(8)
            .map(|b| f64::from_le_bytes(b.try_into().unwrap_or([0; 8])))
            .collect();
        c.fields.push((name.to_string(), values));
    }
    Ok(c)
}

// ---------------------------------------------------------------------------------------------
// JSON schemas

/// `hotfrac.Scalars` (and `hotfrac.Thermal`): every column a number, its unit in the
/// description.
fn scalars_schema(series: &ScalarSeries, title: &str, description: &str) -> Value {
    let properties: Map<String, Value> = series
        .columns
        .iter()
        .enumerate()
        .map(|(k, c)| {
            let unit = series.units.get(k).map(String::as_str).unwrap_or("");
            (c.clone(), json!({"type": "number", "description": unit}))
        })
        .collect();
    json!({
        "title": title,
        "description": description,
        "type": "object",
        "properties": properties,
    })
}

/// `hotfrac.FrameInfo`: the exact time and step of the point cloud that follows.
fn frame_info_schema() -> Value {
    json!({
        "title": "hotfrac.FrameInfo",
        "description": "The exact time and step of the next message on the point-cloud topic of the same name without _info (its timestamp holds whole nanoseconds)",
        "type": "object",
        "properties": {
            "time_s": {"type": "number", "description": "s, on the record's clock"},
            "step": {"type": "integer", "minimum": 0, "description": "mechanical step"}
        }
    })
}

/// `hotfrac.Cracks`: the crack list.
fn cracks_schema() -> Value {
    let num = |d: &str| json!({"type": "number", "description": d});
    json!({
        "title": "hotfrac.Cracks",
        "description": "Every fully damaged bond at the end of the run, widths measured at the end",
        "type": "object",
        "properties": {
            "cracks": {
                "type": "array",
                "items": {
                    "type": "object",
                    "properties": {
                        "time_s": num("s, time the bond was removed"),
                        "x": num("m, midpoint of the pair at breakage"),
                        "y": num("m, midpoint of the pair at breakage"),
                        "mode": {"type": "string", "enum": ["tensile", "shear"]},
                        "i": {"type": "integer", "description": "first particle index"},
                        "j": {"type": "integer", "description": "second particle index"},
                        "dn_m": num("m, normal opening"),
                        "ds_m": num("m, tangential offset"),
                        "width_m": num("m, crack width"),
                        "cause": {"type": "string", "enum": ["mechanical", "thermal", "hydraulic", "cooling"], "description": "what made the crack (the coupler's running stage)"}
                    }
                }
            }
        }
    })
}

// ---------------------------------------------------------------------------------------------
// Reading

/// One channel as `describe_mcap` reports it.
struct ChannelInfo {
    topic: String,
    schema: String,
    messages: u64,
}

/// Everything read from a run file.
struct Decoded {
    run: RunRecord,
    channels: Vec<ChannelInfo>,
    span_ns: Option<(u64, u64)>,
    /// Whether the file holds the [`METADATA_NAME`] record of a finished run.
    complete: bool,
}

/// What a physics record's topic holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Part {
    /// `/<name>`: its series.
    Series,
    /// `/<name>_particles`: its particle frames.
    Frames,
    /// `/<name>_particles_info`: the exact time and step of each of its frames.
    FrameInfo,
    /// `/<name>_cells`: its cell frames.
    Cells,
}

/// Parse a run file's bytes. `partial`: accept a file whose run did not finish (a process
/// killed while streaming): it is read up to its last complete record, its names from the
/// [`START_METADATA_NAME`] record and its physics records from the channels' metadata.
fn decode_run(path: &Path, bytes: &[u8], partial: bool) -> Result<Decoded, IoError> {
    let mcap_err = |e| IoError::mcap(path, e);
    let bad = |m: String| IoError::format(path, m);
    if !bytes.starts_with(::mcap::MAGIC) {
        return Err(bad(
            "not an MCAP file (it does not start with the MCAP magic)".into(),
        ));
    }
    let complete_file = matches!(::mcap::Summary::read(bytes), Ok(Some(_)));
    if !complete_file && !partial {
        return Err(bad(
            "no MCAP summary section (was the file written completely?)".into(),
        ));
    }
    let records = if complete_file {
        ::mcap::read::ChunkFlattener::new(bytes)
    } else {
        ::mcap::read::ChunkFlattener::new_with_options(
            bytes,
            ::mcap::read::Options::IgnoreEndMagic.into(),
        )
    }
    .map_err(mcap_err)?;
    let mut schemas: BTreeMap<u16, String> = BTreeMap::new();
    let mut channels: BTreeMap<u16, ::mcap::records::Channel> = BTreeMap::new();
    let mut messages = Vec::new();
    let mut metas = Vec::new();
    for record in records {
        match record {
            Ok(Record::Schema { header, .. }) => {
                schemas.insert(header.id, header.name);
            }
            Ok(Record::Channel(c)) => {
                channels.insert(c.id, c);
            }
            Ok(Record::Message { header, data }) => {
                messages.push((header.channel_id, header.log_time, header.sequence, data))
            }
            Ok(Record::Metadata(m)) => metas.push(m),
            Ok(_) => {}
            // A killed writer leaves a last record cut short: read up to it.
            Err(_) if !complete_file => break,
            Err(e) => return Err(mcap_err(e)),
        }
    }
    let finished = metas.iter().rev().find(|m| m.name == METADATA_NAME);
    let started = metas.iter().find(|m| m.name == START_METADATA_NAME);
    // A run is complete when its summary metadata is there and the file ends with its MCAP
    // summary section (a file cut after the metadata but before the end is still truncated).
    let complete = finished.is_some() && complete_file;
    let meta = match (finished, started) {
        (Some(m), _) => &m.metadata,
        (None, Some(m)) if partial => &m.metadata,
        _ => return Err(bad(format!("no metadata record named {METADATA_NAME:?}"))),
    };
    let key = |k: &str| {
        meta.get(k)
            .ok_or_else(|| bad(format!("metadata {METADATA_NAME:?} has no key {k:?}")))
    };
    let mut run = RunRecord {
        scenario: key("scenario")?.clone(),
        schedule: match key("schedule")?.as_str() {
            "" => Vec::new(),
            s => s.split('\n').map(str::to_string).collect(),
        },
        // A partial file's box: the specimen record's, else the start record's, else none yet
        // (killed while it packed: NaN, which the figures ignore).
        specimen_box: match (
            complete,
            metas
                .iter()
                .rev()
                .find(|m| m.name == SPECIMEN_METADATA_NAME),
        ) {
            (false, Some(m)) => {
                let text = m.metadata.get("specimen_box").ok_or_else(|| {
                    bad(format!(
                        "metadata {SPECIMEN_METADATA_NAME:?} has no key \"specimen_box\""
                    ))
                })?;
                parse_metadata_json(path, "specimen_box", text)?
            }
            (false, None) if !meta.contains_key("specimen_box") => [f64::NAN; 4],
            _ => parse_metadata_json(path, "specimen_box", key("specimen_box")?)?,
        },
        ..RunRecord::default()
    };
    run.summary = if complete {
        parse_metadata_json(path, "summary", key("summary")?)?
    } else {
        Summary {
            scenario: run.scenario.clone(),
            ..Summary::default()
        }
    };

    // Series columns from the /scalars channel metadata.
    let find_channel = |topic: &str| channels.values().find(|c| c.topic == topic);
    match find_channel(SCALARS_TOPIC) {
        Some(c) => (run.series.columns, run.series.units) = series_columns(path, c)?,
        None if !complete => {}
        None => return Err(bad(format!("no {SCALARS_TOPIC} channel"))),
    }

    // The physics records: listed by name; in a file whose run did not finish, named by their
    // channels; in a file written before records had names (a `/thermal` topic or a
    // `thermal_stages` key and no `physics` key), a thermal record if it has any part of one.
    let names: Vec<String> = match meta.get(PHYSICS_KEY) {
        Some(text) => parse_metadata_json(path, PHYSICS_KEY, text)?,
        None if !complete => {
            let mut names: Vec<String> = Vec::new();
            for c in channels.values() {
                if let Some(n) = c.metadata.get(PHYSICS_KEY) {
                    if !names.contains(n) {
                        names.push(n.clone());
                    }
                }
            }
            names
        }
        None => {
            let legacy = find_channel(&physics_topic(THERMAL)).is_some()
                || find_channel(&physics_particles_topic(THERMAL)).is_some()
                || meta.contains_key(&physics_stages_key(THERMAL));
            if legacy {
                vec![THERMAL.to_string()]
            } else {
                Vec::new()
            }
        }
    };
    // Topic → (index in run.physics, what the topic holds).
    let mut physics_topics: BTreeMap<String, (usize, Part)> = BTreeMap::new();
    for (k, name) in names.iter().enumerate() {
        let channel = find_channel(&physics_topic(name));
        let legacy_clock = if name == THERMAL {
            RecordClock::Thermal
        } else {
            RecordClock::Mechanical
        };
        let any_channel = || {
            [
                physics_topic(name),
                physics_particles_topic(name),
                physics_cells_topic(name),
            ]
            .iter()
            .find_map(|t| find_channel(t).and_then(|c| c.metadata.get("clock")))
        };
        let stored = meta
            .get(&physics_clock_key(name))
            .or_else(|| channel.and_then(|c| c.metadata.get("clock")))
            .or_else(any_channel);
        let clock = match stored {
            Some(c) if c == "thermal" => RecordClock::Thermal,
            Some(c) if c == "mechanical" => RecordClock::Mechanical,
            Some(c) => {
                return Err(bad(format!(
                    "physics record {name:?} has clock {c:?}: expected \"thermal\" or \
                     \"mechanical\""
                )))
            }
            None => legacy_clock,
        };
        let mut p = PhysicsRecord::new(name, clock);
        if let Some(c) = channel {
            (p.series.columns, p.series.units) = series_columns(path, c)?;
        }
        let key = physics_stages_key(name);
        if let Some(text) = meta.get(&key) {
            p.stages = parse_metadata_json(path, &key, text)?;
        }
        run.physics.push(p);
        physics_topics.insert(physics_topic(name), (k, Part::Series));
        physics_topics.insert(physics_particles_topic(name), (k, Part::Frames));
        physics_topics.insert(
            frame_info_topic(&physics_particles_topic(name)),
            (k, Part::FrameInfo),
        );
        physics_topics.insert(physics_cells_topic(name), (k, Part::Cells));
    }

    let mut counts: BTreeMap<u16, u64> = BTreeMap::new();
    let mut span_ns: Option<(u64, u64)> = None;
    // Point-cloud topic → the frame info read just before its next cloud.
    let mut pending: BTreeMap<String, FrameInfo> = BTreeMap::new();
    let particles_info = frame_info_topic(PARTICLES_TOPIC);
    for (channel_id, log_time, sequence, data) in &messages {
        *counts.entry(*channel_id).or_default() += 1;
        span_ns = Some(match span_ns {
            Some((a, b)) => (a.min(*log_time), b.max(*log_time)),
            None => (*log_time, *log_time),
        });
        let Some(channel) = channels.get(channel_id) else {
            return Err(bad(format!(
                "message {sequence} on unknown channel {channel_id}"
            )));
        };
        let topic = channel.topic.as_str();
        let at = |e: String| bad(format!("{topic} message {sequence}: {e}"));
        let protobuf = || {
            if channel.message_encoding == "protobuf" {
                Ok(())
            } else {
                Err(at(format!(
                    "message encoding {:?}: this version reads the Foxglove messages as \
                     protobuf (a file of an older hotfrac with JSON point clouds: run it again)",
                    channel.message_encoding
                )))
            }
        };
        let cloud = |pending: &mut BTreeMap<String, FrameInfo>| -> Result<ParticleFrame, IoError> {
            protobuf()?;
            let info = pending
                .remove(topic)
                .ok_or_else(|| at(format!("no {} message before it", frame_info_topic(topic))))?;
            let cloud = <fg::PointCloud as prost::Message>::decode(&data[..])
                .map_err(|e| at(format!("not a protobuf foxglove.PointCloud: {e}")))?;
            parse_point_cloud(&cloud, info).map_err(at)
        };
        match topic {
            SCALARS_TOPIC => {
                let row = parse_scalar_row(&run.series.columns, data).map_err(at)?;
                run.series.rows.push(row);
            }
            PARTICLES_TOPIC => {
                let frame = cloud(&mut pending)?;
                run.frames.push(frame);
            }
            CRACKS_TOPIC => {
                let cracks: Cracks = serde_json::from_slice(data).map_err(|e| at(e.to_string()))?;
                run.cracks = cracks.cracks;
            }
            t if t == particles_info => {
                let info: FrameInfo =
                    serde_json::from_slice(data).map_err(|e| at(e.to_string()))?;
                pending.insert(PARTICLES_TOPIC.to_string(), info);
            }
            _ => match physics_topics.get(topic) {
                Some(&(k, Part::Series)) => {
                    let series = &mut run.physics[k].series;
                    let row = parse_scalar_row(&series.columns, data).map_err(at)?;
                    series.rows.push(row);
                }
                Some(&(k, Part::Frames)) => {
                    let frame = cloud(&mut pending)?;
                    run.physics[k].frames.push(frame);
                }
                Some(&(k, Part::FrameInfo)) => {
                    let info: FrameInfo =
                        serde_json::from_slice(data).map_err(|e| at(e.to_string()))?;
                    pending.insert(physics_particles_topic(&run.physics[k].name), info);
                }
                Some(&(k, Part::Cells)) => {
                    protobuf()?;
                    let cells = parse_cell_scene(data).map_err(at)?;
                    run.physics[k].cells.push(cells);
                }
                None => {}
            },
        }
    }
    // A streamed file holds the peak frame of a lab test after the later ones: frames are
    // kept in (step, time) order, as the record holds them.
    let by_step = |a: &ParticleFrame, b: &ParticleFrame| {
        a.step.cmp(&b.step).then(a.time_s.total_cmp(&b.time_s))
    };
    run.frames.sort_by(by_step);
    for p in &mut run.physics {
        p.frames.sort_by(by_step);
    }

    let channels = channels
        .iter()
        .map(|(id, c)| ChannelInfo {
            topic: c.topic.clone(),
            schema: schemas
                .get(&c.schema_id)
                .cloned()
                .unwrap_or_else(|| "(no schema)".to_string()),
            messages: counts.get(id).copied().unwrap_or(0),
        })
        .collect();
    Ok(Decoded {
        run,
        channels,
        span_ns,
        complete,
    })
}
/// The column names and units of a series channel, from its `columns` and `units` metadata.
fn series_columns(
    path: &Path,
    channel: &::mcap::records::Channel,
) -> Result<(Vec<String>, Vec<String>), IoError> {
    let topic = &channel.topic;
    let list = |k: &str| -> Result<Vec<String>, IoError> {
        let text = channel.metadata.get(k).ok_or_else(|| {
            IoError::format(path, format!("{topic} channel metadata has no {k:?}"))
        })?;
        serde_json::from_str(text)
            .map_err(|e| IoError::format(path, format!("{topic} channel metadata {k:?}: {e}")))
    };
    Ok((list("columns")?, list("units")?))
}

/// A JSON value stored in the `hotfrac` metadata record under `key`.
fn parse_metadata_json<T: serde::de::DeserializeOwned>(
    path: &Path,
    key: &str,
    text: &str,
) -> Result<T, IoError> {
    serde_json::from_str(text)
        .map_err(|e| IoError::format(path, format!("metadata key {key:?}: {e}")))
}

/// One `/scalars` message back to a row in `columns` order (`null` → NaN).
fn parse_scalar_row(columns: &[String], data: &[u8]) -> Result<Vec<f64>, String> {
    let value: Value = serde_json::from_slice(data).map_err(|e| e.to_string())?;
    let object = value.as_object().ok_or("not a JSON object")?;
    columns
        .iter()
        .map(|c| match object.get(c) {
            Some(Value::Null) => Ok(f64::NAN),
            Some(v) => v.as_f64().ok_or_else(|| format!("{c:?} is not a number")),
            None => Err(format!("no value for column {c:?}")),
        })
        .collect()
}

/// A point cloud and its frame info back to a frame: `x`, `y`, `radius` and every other
/// field except `z`.
fn parse_point_cloud(cloud: &fg::PointCloud, info: FrameInfo) -> Result<ParticleFrame, String> {
    let data = &cloud.data;
    let stride = cloud.point_stride as usize;
    if stride == 0 || !data.len().is_multiple_of(stride) {
        return Err(format!(
            "data length {} is not a multiple of point_stride {stride}",
            data.len()
        ));
    }
    let n = data.len() / stride;
    let mut columns = Vec::with_capacity(cloud.fields.len());
    for field in &cloud.fields {
        let offset = field.offset as usize;
        if field.r#type != FLOAT64 || offset + 8 > stride {
            return Err(format!(
                "field {:?} (type {}, offset {offset}) is not a FLOAT64 inside the point stride",
                field.name, field.r#type
            ));
        }
        let values: Vec<f64> = (0..n)
            .map(|p| {
                let start = p * stride + offset;
                let mut b = [0u8; 8];
                b.copy_from_slice(&data[start..start + 8]);
                f64::from_le_bytes(b)
            })
            .collect();
        columns.push((field.name.clone(), values));
    }
    let mut take = |name: &str| {
        columns
            .iter()
            .position(|(c, _)| c == name)
            .map(|k| columns.remove(k).1)
            .ok_or_else(|| format!("no field {name:?}"))
    };
    let x = take("x")?;
    let y = take("y")?;
    let radius = take("radius")?;
    // z is always 0 in a 2D run; drop it if present.
    let _ = take("z");
    Ok(ParticleFrame {
        time_s: info.time_s,
        step: info.step,
        x,
        y,
        radius,
        fields: columns,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{
        sample_heated_record, sample_injection_record, sample_record, sample_thermal_record,
        test_dir,
    };

    #[test]
    fn cells_round_trip_exactly_and_follow_the_scene_layout() {
        let dir = test_dir("mcap_cells");
        let p = dir.join("run.mcap");
        let mut run = sample_injection_record();
        // Awkward values: NaN and infinite fields, an empty frame with and without offsets.
        let fluid = run.physics_mut("fluid").unwrap();
        fluid.cells[1].fields[0].1[4] = f64::NAN;
        fluid.cells[1].fields[1].1[7] = f64::INFINITY;
        fluid.cells[1].x[0] = 0.1 + 0.2;
        fluid.cells.push(CellFrame {
            time_s: 1.0,
            step: 999,
            offsets: vec![0],
            ..CellFrame::default()
        });
        fluid.cells.push(CellFrame::default());
        write_run_mcap(&p, &run).unwrap();
        let back = read_run_mcap(&p).unwrap();
        let (a, b) = (
            run.physics("fluid").unwrap(),
            back.physics("fluid").unwrap(),
        );
        assert_eq!(a.cells.len(), b.cells.len());
        for (x, y) in a.cells.iter().zip(&b.cells) {
            assert_eq!(
                (x.time_s, x.step, &x.offsets),
                (y.time_s, y.step, &y.offsets)
            );
            assert_eq!((&x.x, &x.y), (&y.x, &y.y));
            for ((n, u), (m, v)) in x.fields.iter().zip(&y.fields) {
                assert_eq!(n, m);
                let bits = |w: &[f64]| w.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(u), bits(v), "{n} at step {}", x.step);
            }
        }
        assert_eq!(b.clock, RecordClock::Mechanical);
        assert!(b.series.columns.is_empty());

        let bytes = std::fs::read(&p).unwrap();
        let summary = ::mcap::Summary::read(&bytes).unwrap().unwrap();
        let topics: Vec<&str> = summary
            .channels
            .values()
            .map(|c| c.topic.as_str())
            .collect();
        // No series channel for a record without columns.
        assert!(!topics.contains(&"/fluid"), "{topics:?}");
        assert!(topics.contains(&"/fluid_cells"), "{topics:?}");
        let mut n = 0;
        for m in ::mcap::MessageStream::new(&bytes).unwrap() {
            let m = m.unwrap();
            if m.channel.topic != "/fluid_cells" {
                continue;
            }
            let schema = m.channel.schema.as_ref().unwrap();
            assert_eq!(schema.name, "foxglove.SceneUpdate");
            assert_eq!(schema.encoding, "protobuf");
            assert_eq!(m.channel.message_encoding, "protobuf");
            let v = <fg::SceneUpdate as prost::Message>::decode(&m.data[..]).unwrap();
            let cells = &a.cells[n];
            assert_eq!(m.log_time, time_ns(cells.time_s));
            let e = &v.entities[0];
            assert_eq!(e.frame_id, FRAME_ID);
            assert_eq!(e.id, "fluid_cells");
            assert_eq!(e.timestamp.unwrap().total_nanos(), m.log_time);
            let lines = &e.lines;
            assert_eq!(lines.len(), cells.len());
            if n == 1 {
                // A closed loop per domain with its three vertices, coloured by pressure on
                // the record's range: the peak domain darkest blue, a dry one light grey.
                assert_eq!(lines[0].r#type, fg::line_primitive::Type::LineLoop as i32);
                assert_eq!(lines[0].points.len(), 3);
                let p = &cells.fields[0].1;
                let k = (0..p.len())
                    .filter(|&k| p[k].is_finite())
                    .max_by(|&i, &j| p[i].total_cmp(&p[j]))
                    .unwrap();
                let c = lines[k].color.unwrap();
                assert_eq!(c.r * 255.0, 8.0);
                assert!((c.b * 255.0 - 107.0).abs() < 1e-9);
                let dry = lines[34].color.unwrap();
                assert_eq!(dry.g, 222.0 / 255.0);
                // The exact frame in the entity's metadata.
                let keys: Vec<&str> = e.metadata.iter().map(|m| m.key.as_str()).collect();
                assert_eq!(
                    keys,
                    ["time_s", "step", "field.pressure_mpa", "field.saturation"]
                );
            }
            n += 1;
        }
        assert_eq!(n, a.cells.len());
        // The clock is kept without a series channel, also for a record on the thermal clock.
        run.physics_mut("fluid").unwrap().clock = RecordClock::Thermal;
        write_run_mcap(&p, &run).unwrap();
        let back = read_run_mcap(&p).unwrap();
        assert_eq!(back.physics("fluid").unwrap().clock, RecordClock::Thermal);
        // Bad cells are refused on write.
        let mut bad = run.clone();
        bad.physics[0].cells[0].offsets[1] = 10_000;
        let err = write_run_mcap(&p, &bad).unwrap_err().to_string();
        assert!(
            err.contains("fluid cells: cells at step 0: offsets"),
            "{err}"
        );
        let mut bad = run.clone();
        bad.physics[0].cells[0].fields[1].1.pop();
        let err = write_run_mcap(&p, &bad).unwrap_err().to_string();
        assert!(err.contains("\"saturation\" has 34 values for 35"), "{err}");
        let mut bad = run.clone();
        bad.physics[0].cells[0].y[2] = f64::NAN;
        let err = write_run_mcap(&p, &bad).unwrap_err().to_string();
        assert!(err.contains("vertex 2 is not finite"), "{err}");
        // A name whose topics are another record's is refused.
        let mut bad = run.clone();
        bad.physics
            .push(PhysicsRecord::new("fluid_cells", RecordClock::Mechanical));
        assert!(write_run_mcap(&p, &bad).is_err());
    }

    #[test]
    fn describe_lists_the_fluid_numbers_and_cells() {
        let dir = test_dir("mcap_describe_fluid");
        let p = dir.join("run.mcap");
        write_run_mcap(&p, &sample_injection_record()).unwrap();
        let text = describe_mcap(&p).unwrap();
        for needle in [
            "/fluid_cells       foxglove.SceneUpdate         3 messages",
            "fluid: no series (mechanical clock)",
            "fluid cells (/fluid_cells): 3 frames, t = 0 s .. 0.0013000000000000002 s; last: 35 \
             polygons at step 390, pressure_mpa 0 .. 5.88928",
            "breakdown_pressure_mpa       12.5",
            "peak_borehole_pressure_mpa   12.5",
            "injected_volume_m3           1.3e-6",
            "fluid_balance_error          2.5e-13",
            "hydraulic_cracks             3",
        ] {
            assert!(text.contains(needle), "missing {needle:?} in\n{text}");
        }
        assert!(!text.contains("hydraulic_conductivity_m_s"), "{text}");
        // A mechanical run lists none of them.
        write_run_mcap(&p, &sample_record()).unwrap();
        let text = describe_mcap(&p).unwrap();
        for absent in ["breakdown", "hydraulic_cracks", "fluid_balance", "cells"] {
            assert!(!text.contains(absent), "{absent} in\n{text}");
        }
    }

    #[test]
    fn round_trip_reads_back_everything() {
        let dir = test_dir("mcap_rt");
        let p = dir.join("run.mcap");
        let mut run = sample_record();
        run.series.rows[3][1] = f64::NAN;
        write_run_mcap(&p, &run).unwrap();
        let back = read_run_mcap(&p).unwrap();
        assert!(back.series.rows[3][1].is_nan());
        run.series.rows[3][1] = 0.0;
        let mut back = back;
        back.series.rows[3][1] = 0.0;
        assert_eq!(back, run);
        // Nothing left behind but the file.
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
    }

    #[test]
    fn empty_record_round_trips() {
        let dir = test_dir("mcap_empty");
        let p = dir.join("empty.mcap");
        let run = RunRecord::default();
        write_run_mcap(&p, &run).unwrap();
        assert_eq!(read_run_mcap(&p).unwrap(), run);
    }

    #[test]
    fn messages_follow_the_foxglove_layout() {
        let dir = test_dir("mcap_layout");
        let p = dir.join("run.mcap");
        let run = sample_record();
        write_run_mcap(&p, &run).unwrap();
        let bytes = std::fs::read(&p).unwrap();
        let mut seen = BTreeMap::<String, u64>::new();
        let mut infos = Vec::new();
        for m in ::mcap::MessageStream::new(&bytes).unwrap() {
            let m = m.unwrap();
            let schema = m.channel.schema.as_ref().unwrap();
            let foxglove = schema.name.starts_with("foxglove.");
            let (schema_encoding, encoding) = if foxglove {
                ("protobuf", "protobuf")
            } else {
                ("jsonschema", "json")
            };
            assert_eq!(schema.encoding, schema_encoding, "{}", m.channel.topic);
            assert_eq!(m.channel.message_encoding, encoding, "{}", m.channel.topic);
            let v: Value = if foxglove {
                Value::Null
            } else {
                serde_json::from_slice(&m.data).unwrap()
            };
            *seen.entry(m.channel.topic.clone()).or_default() += 1;
            match m.channel.topic.as_str() {
                SCALARS_TOPIC => {
                    assert_eq!(schema.name, "hotfrac.Scalars");
                    let t = v["time_s"].as_f64().unwrap();
                    assert_eq!(m.log_time, (t * 1e9).round() as u64);
                    let s: Value = serde_json::from_slice(&schema.data).unwrap();
                    assert_eq!(
                        s["properties"]["stress_mpa"]["description"],
                        "MPa (compression positive)"
                    );
                }
                "/particles_info" => {
                    assert_eq!(schema.name, "hotfrac.FrameInfo");
                    infos.push((m.log_time, v["time_s"].as_f64().unwrap()));
                }
                PARTICLES_TOPIC => {
                    assert_eq!(schema.name, "foxglove.PointCloud");
                    // The schema is the official FileDescriptorSet of the foxglove crate.
                    assert_eq!(
                        schema.data.as_ref(),
                        <fg::PointCloud as foxglove::Encode>::get_schema()
                            .unwrap()
                            .data
                            .as_ref()
                    );
                    // Its info came just before, at the same log time.
                    let k = seen[PARTICLES_TOPIC] as usize - 1;
                    assert_eq!(infos.len(), k + 1);
                    assert_eq!(infos[k].0, m.log_time);
                    assert_eq!(infos[k].1, run.frames[k].time_s);
                    let v = <fg::PointCloud as prost::Message>::decode(&m.data[..]).unwrap();
                    assert_eq!(v.frame_id, "specimen");
                    assert_eq!(v.pose.unwrap().orientation.unwrap().w, 1.0);
                    let names: Vec<&str> = v.fields.iter().map(|f| f.name.as_str()).collect();
                    assert_eq!(
                        names,
                        ["x", "y", "z", "radius", "temperature_c", "speed_m_s"]
                    );
                    assert_eq!(v.point_stride, 48);
                    assert_eq!(v.fields[5].offset, 40);
                    assert_eq!(v.fields[5].r#type, 8);
                    let data = &v.data;
                    assert_eq!(data.len(), 48 * 48);
                    // Second point's x, and z = 0.
                    let x1 = f64::from_le_bytes(data[48..56].try_into().unwrap());
                    assert_eq!(x1, run.frames[k].x[1]);
                    assert_eq!(&data[16..24], &[0u8; 8]);
                    assert_eq!(v.timestamp.unwrap().total_nanos(), m.log_time);
                }
                CRACKS_TOPIC => {
                    assert_eq!(schema.name, "hotfrac.Cracks");
                    assert_eq!(v["cracks"].as_array().unwrap().len(), run.cracks.len());
                    assert_eq!(v["cracks"][2]["mode"], "shear");
                    let end = run.series.rows.last().unwrap()[0];
                    assert_eq!(m.log_time, time_ns(end));
                }
                CRACKS_SCENE_TOPIC => {
                    assert_eq!(schema.name, "foxglove.SceneUpdate");
                    let v = <fg::SceneUpdate as prost::Message>::decode(&m.data[..]).unwrap();
                    let lines = &v.entities[0].lines;
                    assert_eq!(lines.len(), run.cracks.len());
                    assert_eq!(lines[0].points.len(), 2);
                }
                other => panic!("unexpected topic {other}"),
            }
        }
        let expected = BTreeMap::from([
            (SCALARS_TOPIC.to_string(), run.series.rows.len() as u64),
            (PARTICLES_TOPIC.to_string(), 3),
            ("/particles_info".to_string(), 3),
            (CRACKS_TOPIC.to_string(), 1),
            (CRACKS_SCENE_TOPIC.to_string(), 1),
        ]);
        assert_eq!(seen, expected);

        let summary = ::mcap::Summary::read(&bytes).unwrap().unwrap();
        // The record of the finished run (after the one written at the start).
        let index = summary
            .metadata_indexes
            .iter()
            .find(|m| m.name == METADATA_NAME)
            .unwrap();
        let meta = ::mcap::read::metadata(&bytes, index).unwrap();
        assert_eq!(meta.name, "hotfrac");
        assert_eq!(meta.metadata["schedule"], run.schedule.join("\n"));
        assert_eq!(meta.metadata["specimen_box"], "[0.0,0.0,0.012,0.014]");
    }

    #[test]
    fn describe_lists_channels_counts_and_key_numbers() {
        let dir = test_dir("mcap_describe");
        let p = dir.join("run.mcap");
        let run = sample_record();
        write_run_mcap(&p, &run).unwrap();
        let text = describe_mcap(&p).unwrap();
        for needle in [
            "/scalars",
            "hotfrac.Scalars",
            "foxglove.PointCloud",
            "      50 messages",
            "last frame: 48 particles",
            "cracks: 7 (tensile 5, shear 2, thermal 2)",
            "stage 2 loading: wall velocity 0.05 m/s",
            "peak_stress_mpa              183.4",
            "particle_steps_per_second    4.9000e6",
            "youngs_modulus_gpa",
        ] {
            assert!(text.contains(needle), "missing {needle:?} in\n{text}");
        }
        assert!(!text.contains("residual_stress_mpa"), "{text}");
    }

    #[test]
    fn bad_inputs_are_errors_not_panics() {
        let dir = test_dir("mcap_bad");
        let p = dir.join("junk.mcap");
        std::fs::write(&p, b"definitely not an mcap file").unwrap();
        let err = read_run_mcap(&p).unwrap_err();
        assert!(err.to_string().contains("junk.mcap"), "{err}");

        // A truncated file.
        let good = dir.join("good.mcap");
        write_run_mcap(&good, &sample_record()).unwrap();
        let bytes = std::fs::read(&good).unwrap();
        std::fs::write(&p, &bytes[..bytes.len() / 2]).unwrap();
        assert!(read_run_mcap(&p).is_err());
        // `hotfrac inspect` reads what is there (a streamed run killed midway) and says so.
        let text = describe_mcap(&p).unwrap();
        assert!(text.contains("INCOMPLETE"), "{text}");
        assert!(read_partial_run_mcap(&p).is_ok_and(|(_, complete)| !complete));

        // Inconsistent frames are refused on write, and nothing is left behind.
        let mut run = sample_record();
        run.frames[1].radius.pop();
        let out = dir.join("bad_frame.mcap");
        let err = write_run_mcap(&out, &run).unwrap_err();
        assert!(
            err.to_string().contains("\"radius\" has 47 values"),
            "{err}"
        );
        assert!(!out.exists());
    }

    #[test]
    fn thermal_record_round_trips_exactly() {
        let dir = test_dir("mcap_thermal_rt");
        let p = dir.join("run.mcap");
        let mut run = sample_heated_record();
        write_run_mcap(&p, &run).unwrap();
        let back = read_run_mcap(&p).unwrap();
        let (t, b) = (run.thermal().unwrap(), back.thermal().unwrap());
        assert_eq!(b.series, t.series);
        assert_eq!(b.stages, t.stages);
        assert_eq!(b.frames, t.frames);
        assert_eq!(back, run);

        // A non-finite thermal value comes back as NaN, the rest unchanged.
        let thermal = run.thermal_mut().unwrap();
        thermal.series.rows[2][7] = f64::INFINITY;
        write_run_mcap(&p, &run).unwrap();
        let mut back = read_run_mcap(&p).unwrap();
        let row = &mut back.thermal_mut().unwrap().series.rows[2];
        assert!(row[7].is_nan());
        row[7] = f64::INFINITY;
        assert_eq!(back, run);

        // An empty thermal record is still a thermal record, and so is one of another name
        // and clock: every physics record takes the same path.
        let empty = PhysicsRecord::new(THERMAL, RecordClock::Thermal);
        run.physics = vec![empty.clone()];
        write_run_mcap(&p, &run).unwrap();
        assert_eq!(read_run_mcap(&p).unwrap().thermal(), Some(&empty));
        let mut fluid = sample_thermal_record();
        fluid.name = "fluid".into();
        fluid.clock = RecordClock::Mechanical;
        run.physics.push(fluid.clone());
        write_run_mcap(&p, &run).unwrap();
        let back = read_run_mcap(&p).unwrap();
        assert_eq!(back.physics("fluid"), Some(&fluid));
        assert_eq!(back, run);
        // A name that is not an identifier, or one taken twice, is refused.
        run.physics[1].name = "Fluid/x".into();
        assert!(write_run_mcap(&p, &run).is_err());
        run.physics[1].name = THERMAL.into();
        assert!(write_run_mcap(&p, &run).is_err());
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
    }

    #[test]
    fn record_without_thermal_has_no_thermal_parts_and_reads_back_none() {
        let dir = test_dir("mcap_no_thermal");
        let p = dir.join("run.mcap");
        let run = sample_record();
        assert!(run.physics.is_empty());
        write_run_mcap(&p, &run).unwrap();
        // The file looks like one written before the thermal record existed ...
        let bytes = std::fs::read(&p).unwrap();
        let summary = ::mcap::Summary::read(&bytes).unwrap().unwrap();
        let topics: Vec<&str> = summary
            .channels
            .values()
            .map(|c| c.topic.as_str())
            .collect();
        assert!(!topics.contains(&"/thermal"), "{topics:?}");
        assert!(!topics.contains(&"/thermal_particles"), "{topics:?}");
        // The record of the finished run (after the one written at the start).
        let index = summary
            .metadata_indexes
            .iter()
            .find(|m| m.name == METADATA_NAME)
            .unwrap();
        let meta = ::mcap::read::metadata(&bytes, index).unwrap();
        assert!(!meta.metadata.contains_key("thermal_stages"));
        assert_eq!(meta.metadata[PHYSICS_KEY], "[]");
        // ... and reads back without one, and describes without a thermal section.
        assert_eq!(read_run_mcap(&p).unwrap().thermal(), None);
        let text = describe_mcap(&p).unwrap();
        assert!(!text.contains("thermal stages"), "{text}");
    }

    #[test]
    fn thermal_messages_follow_the_layout() {
        let dir = test_dir("mcap_thermal_layout");
        let p = dir.join("run.mcap");
        let run = sample_heated_record();
        let thermal = run.thermal().unwrap();
        write_run_mcap(&p, &run).unwrap();
        let bytes = std::fs::read(&p).unwrap();
        let mut seen = BTreeMap::<String, u64>::new();
        let mut frame_times = Vec::new();
        for m in ::mcap::MessageStream::new(&bytes).unwrap() {
            let m = m.unwrap();
            let schema = m.channel.schema.as_ref().unwrap();
            *seen.entry(m.channel.topic.clone()).or_default() += 1;
            match m.channel.topic.as_str() {
                "/thermal" => {
                    let v: Value = serde_json::from_slice(&m.data).unwrap();
                    assert_eq!(schema.name, "hotfrac.Physics");
                    assert_eq!(m.channel.metadata["clock"], "thermal");
                    assert_eq!(schema.encoding, "jsonschema");
                    let t = v["time_s"].as_f64().unwrap();
                    assert_eq!(m.log_time, time_ns(t));
                    assert!(v["furnace_c"].is_number());
                    let s: Value = serde_json::from_slice(&schema.data).unwrap();
                    assert_eq!(s["properties"]["mean_c"]["description"], "°C");
                    let meta = &m.channel.metadata;
                    let columns: Vec<String> = serde_json::from_str(&meta["columns"]).unwrap();
                    assert_eq!(columns, thermal.series.columns);
                    let units: Vec<String> = serde_json::from_str(&meta["units"]).unwrap();
                    assert_eq!(units, thermal.series.units);
                }
                "/thermal_particles" => {
                    assert_eq!(schema.name, "foxglove.PointCloud");
                    assert_eq!(m.channel.metadata["clock"], "thermal");
                    let v = <fg::PointCloud as prost::Message>::decode(&m.data[..]).unwrap();
                    assert_eq!(v.frame_id, "specimen");
                    let names: Vec<&str> = v.fields.iter().map(|f| f.name.as_str()).collect();
                    assert_eq!(names, ["x", "y", "z", "radius", "temperature_c"]);
                    frame_times.push(m.log_time);
                }
                _ => {}
            }
        }
        assert_eq!(seen["/thermal"], thermal.series.rows.len() as u64);
        assert_eq!(seen["/thermal_particles"], 3);
        assert_eq!(seen["/thermal_particles_info"], 3);
        assert_eq!(seen[SCALARS_TOPIC], run.series.rows.len() as u64);
        // Log time = the frame's thermal-clock time (hours here, far beyond the loading).
        let expected: Vec<u64> = thermal.frames.iter().map(|f| time_ns(f.time_s)).collect();
        assert_eq!(frame_times, expected);
        assert!(expected[2] > 100_000 * 1_000_000_000);

        let summary = ::mcap::Summary::read(&bytes).unwrap().unwrap();
        // The record of the finished run (after the one written at the start).
        let index = summary
            .metadata_indexes
            .iter()
            .find(|m| m.name == METADATA_NAME)
            .unwrap();
        let meta = ::mcap::read::metadata(&bytes, index).unwrap();
        let stages: Value = serde_json::from_str(&meta.metadata["thermal_stages"]).unwrap();
        assert_eq!(stages[0]["name"], "heat");
        assert_eq!(stages[1]["name"], "cool");
        assert_eq!(stages[0]["fourier_number"], 0.1 + 0.2);
    }

    #[test]
    fn describe_mentions_thermal_topics_stages_and_numbers() {
        let dir = test_dir("mcap_describe_thermal");
        let p = dir.join("run.mcap");
        write_run_mcap(&p, &sample_heated_record()).unwrap();
        let text = describe_mcap(&p).unwrap();
        for needle in [
            "/thermal           hotfrac.Physics              9 messages",
            "/thermal_particles foxglove.PointCloud          3 messages",
            "thermal: 9 rows, thermal clock 0 s .. 153334 s (42.59 h); columns: time_s, \
             furnace_c,",
            "thermal frames: 3 at t = 0 s, 76667 s (21.30 h), 153334 s (42.59 h); 48 particles, \
             fields: temperature_c",
            "thermal stages:",
            "(/thermal* on the thermal clock, the others on the mechanical one)",
            "  heat  76667 s (21.30 h), Fourier 0.30000000000000004, 4 increments, 12345 \
             mechanical steps (max 4001 per increment, 1 unconverged), 987 heat steps, 5 cracks",
            "  cool  76667 s (21.30 h), Fourier 0.30000000000000004, 4 increments, 12345 \
             mechanical steps (max 4001 per increment), 987 heat steps, 0 cracks",
            "thermal_cracks               5",
            "heat_balance_error           3e-15",
            "treatment_temperature_c      600",
            "treatment_rate_c_per_min     0.45",
        ] {
            assert!(text.contains(needle), "missing {needle:?} in\n{text}");
        }
        assert!(!text.contains("conductivity_w_mk"), "{text}");
    }

    #[test]
    fn bad_thermal_parts_are_refused_on_write() {
        let dir = test_dir("mcap_bad_thermal");
        let out = dir.join("bad.mcap");
        let mut run = sample_heated_record();
        run.thermal_mut().unwrap().series.rows[4].pop();
        let err = write_run_mcap(&out, &run).unwrap_err().to_string();
        assert!(
            err.contains("thermal series row 4 has 8 values but there are 9 columns"),
            "{err}"
        );
        let mut run = sample_heated_record();
        run.thermal_mut().unwrap().frames[2].fields[0].1.pop();
        let err = write_run_mcap(&out, &run).unwrap_err().to_string();
        assert!(
            err.contains("thermal frame at step 80000: field \"temperature_c\" has 47 values"),
            "{err}"
        );
        assert!(!out.exists());
    }

    #[test]
    fn durations_read_in_minutes_or_hours() {
        assert_eq!(fmt_duration(0.0), "0 s");
        assert_eq!(fmt_duration(59.5), "59.5 s");
        assert_eq!(fmt_duration(90.0), "90 s (1.5 min)");
        assert_eq!(fmt_duration(9000.0), "9000 s (2.50 h)");
    }

    #[test]
    fn number_formatting() {
        assert_eq!(fmt_num(1e-8), "1e-8");
        assert_eq!(fmt_num(0.0005), "5e-4");
        assert_eq!(fmt_num(183.4), "183.4");
        assert_eq!(fmt_num(0.0), "0");
        assert_eq!(fmt_ns(163_333_000), "0.163333000");
        assert_eq!(fmt_ns(3_000_000_007), "3.000000007");
    }

    #[test]
    fn time_conversion() {
        assert_eq!(time_ns(1.5e-9), 2);
        assert_eq!(time_ns(-1.0), 0);
        assert_eq!(time_ns(f64::NAN), 0);
        let t = timestamp(3_000_000_007);
        assert_eq!((t.sec(), t.nsec()), (3, 7));
        assert_eq!(t.total_nanos(), 3_000_000_007);
        assert_eq!(timestamp(u64::MAX).sec(), u32::MAX);
    }
}
