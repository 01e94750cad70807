//! The checkpoint's file (`flight.checkpoint.path`, by default on the
//! /dev/shm tmpfs): mapped once, shared, so what the loop wrote is in the
//! file whatever way the process ends; the next process reads it, and the
//! mission's end removes it. Writing into the map is plain stores (the
//! pages are touched when the region is formatted, and locked with
//! `mlockall` when the real-time setup asks for it).

use flight::app::FlightApp;
use flight::checkpoint::{Checkpoint, Layout};
use memmap2::MmapMut;
use msgs::messages::SensorFrame;
use msgs::summary::CheckpointStats;
use runtime::stats::Latency;
use std::fs::OpenOptions;
use std::path::{Path, PathBuf};

/// The mapped checkpoint of the running mission.
pub struct Store {
    map: MmapMut,
    layout: Layout,
    path: PathBuf,
    write: Latency,
    snapshot: Latency,
    snapshot_bytes: u64,
    entry_bytes: u64,
}

/// The file's bytes, if it exists (read before mapping: a restore reads a copy).
pub fn read(path: &Path) -> Option<Vec<u8>> {
    std::fs::read(path).ok()
}

fn map(path: &Path, len: usize, fresh: bool) -> std::io::Result<MmapMut> {
    let f = OpenOptions::new().read(true).write(true).create(true).truncate(fresh).open(path)?;
    if fresh || f.metadata()?.len() != len as u64 {
        f.set_len(len as u64)?;
    }
    // SAFETY: the file is this mission's flight process's alone (its
    // instance's name); no other process writes it while it is mapped.
    unsafe { MmapMut::map_mut(&f) }
}

impl Store {
    /// A fresh checkpoint for the mission flown from `first`.
    pub fn create(
        path: &Path,
        app: &FlightApp,
        every: u64,
        mission: u64,
        first: &SensorFrame,
    ) -> std::io::Result<Self> {
        let layout = Layout::for_app(app, every);
        let mut map = map(path, layout.region_bytes(), true)?;
        // Every page touched now, not in the loop.
        map.fill(0);
        Checkpoint::format(&mut map, layout, mission, first);
        Ok(Self::new(map, layout, path))
    }

    /// The checkpoint a restored process goes on writing into.
    pub fn adopt(path: &Path, layout: Layout) -> std::io::Result<Self> {
        let map = map(path, layout.region_bytes(), false)?;
        Ok(Self::new(map, layout, path))
    }

    fn new(map: MmapMut, layout: Layout, path: &Path) -> Self {
        Self {
            map,
            layout,
            path: path.to_path_buf(),
            write: Latency::default(),
            snapshot: Latency::default(),
            snapshot_bytes: 0,
            entry_bytes: 0,
        }
    }

    pub fn checkpoint(&mut self) -> Checkpoint<'_> {
        Checkpoint::open(&mut self.map, self.layout)
    }

    /// One cycle's writes took `write_ns` (`snapshot_ns` of it the
    /// snapshot, `snapshot_bytes` long, when one was due).
    pub fn record(&mut self, write_ns: u64, entry_bytes: usize, snapshot: Option<(u64, usize)>) {
        self.write.record_ns(write_ns);
        self.entry_bytes = self.entry_bytes.max(entry_bytes as u64);
        if let Some((ns, bytes)) = snapshot {
            self.snapshot.record_ns(ns);
            self.snapshot_bytes = bytes as u64;
        }
    }

    pub fn stats(&self) -> CheckpointStats {
        CheckpointStats {
            region_bytes: self.layout.region_bytes() as u64,
            snapshot_bytes: self.snapshot_bytes,
            entry_bytes: self.entry_bytes,
            snapshot_every: self.layout.snapshot_every,
            write_us: self.write.percentiles().unwrap_or_default(),
            snapshot_us: self.snapshot.percentiles().unwrap_or_default(),
        }
    }

    /// The mission ended: nothing to restart from.
    pub fn remove(self) {
        let _ = std::fs::remove_file(&self.path);
    }
}
