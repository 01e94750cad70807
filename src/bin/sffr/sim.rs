//! `sffr sim`: one mission in one process, lockstep.

use crate::common::{bad, failed, json, load, write, Error};
use msgs::LaunchConfig;
use runtime::ConfigArgs;
use std::path::{Path, PathBuf};

/// `sffr sim`, with `record` the mission's messages (and 3D scene) to MCAP.
pub(crate) fn sim(
    config: &ConfigArgs,
    out: &Path,
    timing: bool,
    record: Option<PathBuf>,
    no_scene: bool,
) -> Result<(), Error> {
    let (cfg, dir) = load(config)?;
    let opts = sffr::sim::SimOptions { timing, progress: true, ..Default::default() };
    let res = match &record {
        None => sffr::sim::run(&cfg, &dir, opts)?,
        Some(path) => sim_recorded(&cfg, &dir, opts, path, no_scene)?,
    };
    write(out, "summary.json", &json(&res.summary)?)?;
    write(out, "timeseries.csv", &res.timeseries)?;
    sffr::summary::print_summary(&res.summary);
    println!("wrote {}/summary.json and timeseries.csv", out.display());
    Ok(())
}

pub(crate) fn sim_recorded(
    cfg: &LaunchConfig,
    dir: &Path,
    opts: sffr::sim::SimOptions,
    path: &Path,
    no_scene: bool,
) -> Result<sffr::sim::SimOutput, Error> {
    if let Some(d) = path.parent() {
        std::fs::create_dir_all(d).map_err(|e| Error::Failed(format!("cannot create {}: {e}", d.display())))?;
    }
    let outputs = reference::robot::output_labels(cfg, dir).map_err(bad)?;
    let meta = ground::recorder::recording_metadata(cfg, "sffr sim", &outputs);
    let rec = if no_scene {
        ground::McapRecorder::create(path, &meta)
    } else {
        let scene = ground::scene::Scene::new(cfg, dir).map_err(bad)?;
        ground::McapRecorder::create_with_scene(path, &meta, scene)
    };
    let mut rec = rec.map_err(failed)?;
    let res = sffr::sim::run_recorded(cfg, dir, opts, Some(&mut rec))?;
    let st = rec.finish().map_err(failed)?;
    println!(
        "recorded {} messages ({} of them on the 3D scene's channels) to {}",
        st.messages.iter().sum::<u64>() + st.scene_messages,
        st.scene_messages,
        path.display()
    );
    Ok(res)
}
