//! # hotfrac-io
//!
//! Every file format of hotfrac. The physics crates fill the in-memory records of
//! [`hotfrac_core::record`]; this crate writes (and reads back) them:
//!
//! * [`json`]: `summary.json` ([`write_summary`], [`read_summary`]);
//! * [`csv`]: the scalar time series as CSV ([`write_series_csv`], [`read_series_csv`]);
//! * [`mod@mcap`]: the whole run as one MCAP file that opens in Foxglove Studio
//!   ([`write_run_mcap`], [`read_run_mcap`], [`describe_mcap`]);
//! * [`plot`]: PNG figures ([`line_plot_png`], [`line_plot_marked_png`], [`crack_pattern_png`],
//!   [`crack_slip_png`],
//!   [`particle_field_png`], [`particle_field_scaled_png`], [`temperature_map_png`],
//!   [`fluid_map_png`]);
//! * [`outputs`]: the output directory of a run ([`write_run_dir`]), including the thermal
//!   treatment's files ([`temperature_snapshots`], [`temperature_range`]);
//! * [`stream`]: the same outputs written as the run goes ([`StreamWriter`]: series rows and
//!   MCAP messages as they are recorded, `summary.json` last);
//! * [`vtk`]: ParaView files (VTK XML with `vtkio`, a `.pvd` time series) of particles, cracks,
//!   walls and, later, fluid domains ([`write_run_vtk`], [`write_domains_vtk`]);
//! * [`sweep`]: sweep files (a base scenario and the fields to vary) and the sweep table.
//!
//! Every whole-file write is atomic ([`atomic`]): an interrupted run never leaves a truncated
//! file; the streamed `series.csv` and `run.mcap` hold whole lines and whole MCAP chunks up to
//! their last flush. Every
//! failure is an [`IoError`] naming the file and what was wrong; bad files never panic.
//!
//! ```
//! use hotfrac_core::record::ScalarSeries;
//! use hotfrac_io::{read_series_csv, write_series_csv};
//!
//! let dir = std::env::temp_dir().join(format!("hotfrac-io-doc-{}", std::process::id()));
//! std::fs::create_dir_all(&dir)?;
//! let mut series = ScalarSeries::new(&[("time_s", "s"), ("stress_mpa", "MPa")]);
//! series.push(vec![0.0, 0.0]);
//! series.push(vec![1.0e-6, 0.1 + 0.2]);
//! let path = dir.join("series.csv");
//! write_series_csv(&path, &series)?;
//! let back = read_series_csv(&path)?;
//! assert_eq!(back.columns, series.columns);
//! assert_eq!(back.rows, series.rows); // bit-exact
//! # std::fs::remove_dir_all(&dir)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod atomic;
pub mod checkpoint;
pub mod csv;
pub mod curve_measures;
pub mod error;
pub mod json;
pub mod mcap;
pub mod outputs;
pub mod packing_file;
pub mod plot;
pub mod scenario;
pub mod stream;
mod style;
pub mod sweep;
#[cfg(test)]
mod test_support;
pub mod vtk;

pub use crate::atomic::{with_temp_path, write_atomic};
pub use crate::csv::{read_series_csv, write_series_csv};
pub use crate::error::IoError;
pub use crate::json::{read_summary, write_summary};
pub use crate::mcap::{
    describe_mcap, read_partial_run_mcap, read_run_mcap, write_run_mcap, McapStream,
};
pub use crate::outputs::{
    temperature_range, temperature_snapshots, write_run_dir, write_run_dir_with, OutputOptions,
};
pub use crate::plot::{
    crack_pattern_png, crack_rose_png, crack_slip_png, fluid_map_png, injection_grid_png,
    line_plot_marked_png, line_plot_png, particle_field_png, particle_field_scaled_png,
    pressure_range, temperature_map_png, BoreholeMark, ColourMap, Curve, InjectionPanel, LinePlot,
    Marker, PressureRow,
};
pub use crate::stream::{StreamOptions, StreamWriter};
pub use crate::vtk::{read_polydata, read_pvd, write_domains_vtk, write_run_vtk};
