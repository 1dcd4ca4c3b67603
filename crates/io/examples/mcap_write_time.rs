//! Size and write time of `run.mcap`: reads a run file, writes the same record with this
//! build's writer `ROUNDS` times (default 5) and prints the file size and the fastest write.
//!
//! `cargo run --release -p hotfrac-io --example mcap_write_time -- RUN.mcap|RECORD.json [ROUNDS]`
//! (`HOTFRAC_DUMP_RECORD=FILE.json` also saves the record read, as JSON)
//! (docs/performance.md, "Foxglove protobuf schemas").

use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let input = args
        .next()
        .ok_or("usage: mcap_write_time RUN.mcap [ROUNDS]")?;
    let rounds: usize = args.next().map(|r| r.parse()).transpose()?.unwrap_or(5);
    let t = Instant::now();
    // A record saved as JSON by `HOTFRAC_DUMP_RECORD` (so two builds whose readers differ
    // time the same record), or a run file.
    let run: hotfrac_core::record::RunRecord = if input.ends_with(".json") {
        serde_json::from_slice(&std::fs::read(&input)?)?
    } else {
        hotfrac_io::read_run_mcap(std::path::Path::new(&input))?
    };
    let read = t.elapsed().as_secs_f64();
    if let Ok(dump) = std::env::var("HOTFRAC_DUMP_RECORD") {
        std::fs::write(&dump, serde_json::to_vec(&run)?)?;
    }
    let dir = std::env::temp_dir().join(format!("hotfrac-mcap-time-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let out = dir.join("run.mcap");
    let mut times = Vec::new();
    for _ in 0..rounds.max(1) {
        let t = Instant::now();
        hotfrac_io::write_run_mcap(&out, &run)?;
        times.push(t.elapsed().as_secs_f64());
    }
    let size = std::fs::metadata(&out)?.len();
    // Message bytes per topic before chunk compression.
    let bytes = std::fs::read(&out)?;
    let mut per_topic = std::collections::BTreeMap::<String, (u64, usize)>::new();
    for m in mcap::MessageStream::new(&bytes)? {
        let m = m?;
        let e = per_topic.entry(m.channel.topic.clone()).or_default();
        e.0 += 1;
        e.1 += m.data.len();
    }
    for (topic, (n, b)) in &per_topic {
        println!("  {topic:<24} {n:>6} messages {b:>12} bytes uncompressed");
    }
    let t = Instant::now();
    let back = hotfrac_io::read_run_mcap(&out)?;
    let read_back = t.elapsed().as_secs_f64();
    let fastest = times.iter().copied().fold(f64::INFINITY, f64::min);
    println!(
        "{input}: {} rows, {} frames of {} particles, {} cracks",
        run.series.rows.len(),
        run.frames.len(),
        run.frames.last().map_or(0, |f| f.x.len()),
        run.cracks.len()
    );
    println!(
        "written: {size} bytes; write fastest {fastest:.4} s of {} ({}); read input {read:.4} s, \
         read back {read_back:.4} s; round trip equal: {}",
        times.len(),
        times
            .iter()
            .map(|t| format!("{t:.4}"))
            .collect::<Vec<_>>()
            .join(", "),
        back == run
    );
    std::fs::remove_dir_all(&dir)?;
    Ok(())
}
