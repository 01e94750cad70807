//! `sffr sweep` (whole, or one shard) and `sffr sweep merge`.

use crate::common::{bad, failed, json, load, progress, write, Error};
use msgs::config::ControllerKind;
use runtime::ConfigArgs;
use std::path::{Path, PathBuf};

/// `sffr sweep merge`.
pub(crate) fn sweep_merge(dirs: &[PathBuf], out: &Path) -> Result<(), Error> {
    let mut shards = Vec::new();
    for d in dirs {
        let p = d.join("shard.json");
        let text =
            std::fs::read_to_string(&p).map_err(|e| Error::BadInput(format!("cannot read {}: {e}", p.display())))?;
        let shard = serde_json::from_str::<sffr::sweep::Sweep>(&text)
            .map_err(|e| Error::BadInput(format!("{}: not a sweep shard: {e}", p.display())))?;
        shards.push(shard);
    }
    let sw = sffr::sweep::merge(shards).map_err(Error::BadInput)?;
    let md = write_sweep(&sw, out)?;
    println!("{md}");
    println!("merged {} shards into {}/sweep.json, sweep.md and plots", dirs.len(), out.display());
    Ok(())
}

/// A campaign's sweep.json, sweep.md and plots; returns the markdown.
pub(crate) fn write_sweep(sw: &sffr::sweep::Sweep, out: &Path) -> Result<String, Error> {
    write(out, "sweep.json", &json(sw)?)?;
    let md = sffr::sweep::markdown(sw);
    write(out, "sweep.md", &md)?;
    sffr::sweep::plots(sw, out).map_err(failed)?;
    Ok(md)
}

/// `sffr sweep`, whole or one shard of it.
pub(crate) fn sweep(
    config: &ConfigArgs,
    runs: usize,
    out: &Path,
    kinds: &[ControllerKind],
    shard: Option<&str>,
) -> Result<(), Error> {
    // Validate the file and the names first: bad input is exit code 2.
    load(config)?;
    let shard = shard.map(sffr::sweep::Shard::parse).transpose().map_err(Error::BadInput)?;
    if runs == 0 {
        return Err(bad("--runs must be at least 1"));
    }
    let mine = (0..runs).filter(|&r| shard.is_none_or(|s| s.contains(r))).count();
    let progress = progress(mine * kinds.len(), "sffr sweep");
    let t0 = std::time::Instant::now();
    let sw = sffr::sweep::sweep(&config.config, &config.overrides(), runs, kinds, shard, || {
        if let Ok(mut p) = progress.lock() {
            p.inc(1)
        }
    })
    .map_err(|e| match e {
        sffr::sweep::SweepError::Config(_) => bad(e),
        e => failed(e),
    })?;
    if let Ok(p) = progress.into_inner() {
        p.finish();
    }
    if let Some(s) = shard {
        write(out, "shard.json", &json(&sw)?)?;
        println!(
            "shard {}/{}: {mine} of {runs} runs; wrote {}/shard.json in {:.1} s (join the shards with `sffr sweep merge DIR…`)",
            s.index,
            s.count,
            out.display(),
            t0.elapsed().as_secs_f64()
        );
        return Ok(());
    }
    let md = write_sweep(&sw, out)?;
    println!("{md}");
    println!("wrote {}/sweep.json, sweep.md and plots in {:.1} s", out.display(), t0.elapsed().as_secs_f64());
    Ok(())
}
