//! Warm-restart checkpoints: the flight application's state written where
//! a crash of the process leaves it (a shared-memory file the `flight`
//! binary maps), so that the next process flies on from it.
//!
//! A region holds, in order: a header (magic, [`VERSION`], the mission's
//! hash, the layout, the stamp of the last command sent); the mission's
//! first sensor frame (the cold application is rebuilt from it); two
//! snapshot slots, written in turn every `snapshot_every` cycles; and a
//! journal ring with one entry per cycle — that cycle's inputs (the link's
//! counters after the frames were taken, the newest frame, the
//! telecommands judged before it). A restore loads the newer valid
//! snapshot into the cold application and replays the journal after it
//! through the same code ([`FlightApp::replay`]): the state comes back as
//! it was after the last cycle journaled, bit for bit. Every block
//! carries a CRC-32 over its bytes; a torn or flipped block is ignored
//! (the older snapshot serves) and a region that does not restore whole
//! is refused with its [`ColdStart`] reason — never a half-restored
//! state. Writing allocates nothing: the codec writes straight into the
//! region ([`reference::state`]).

use crate::app::{FlightApp, Link};
use msgs::config::LaunchConfig;
use msgs::messages::SensorFrame;
use msgs::telecommand::Telecommand;
use reference::output_model::OutputModel;
use reference::state::{Reader, State, StateError, Writer};

/// The layout and the codec's version: a region of another version is refused.
/// 3: the messages' arrays carry their lengths (schema 4); 4: so do the
/// flight's vectors and matrices (sized by the robot); 5: the frames carry
/// the end-effectors' attitudes (schema 6).
pub const VERSION: u32 = 5;
const MAGIC: [u8; 8] = *b"SFFRCKPT";
/// Telecommands one journal entry holds (a cycle judges at most this many).
pub const MAX_TELECOMMANDS: usize = 16;
const HEADER: usize = 64;
/// A block's own header: cycle, length, CRC.
const BLOCK: usize = 24;
/// A sensor frame of the largest robot the messages carry fits (tested).
const FRAME_CAPACITY: usize = 2048;
const ENTRY_CAPACITY: usize = 256 + FRAME_CAPACITY + MAX_TELECOMMANDS * 256;

/// Why a start is cold although a region was there.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ColdStart {
    #[error("no checkpoint")]
    Missing,
    #[error("checkpoint of layout version {0}, this flight writes {VERSION}")]
    Version(u32),
    #[error("checkpoint of another mission (mission hash {found:016x}, this one {expected:016x})")]
    OtherMission { found: u64, expected: u64 },
    #[error("checkpoint of another layout ({0} bytes)")]
    Layout(usize),
    #[error("checkpoint's first frame fails its CRC")]
    FirstFrame,
    #[error("no valid snapshot, and the journal does not reach back to the start")]
    NoSnapshot,
    #[error("checkpoint of an earlier run: its last frame is {checkpoint}, the plant sends {live}")]
    EarlierRun { checkpoint: u64, live: u64 },
    #[error("checkpoint does not load: {0}")]
    Load(StateError),
    #[error("flight application: {0}")]
    Build(String),
}

/// Where a region's parts lie, fixed by the mission (the state's size).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    pub snapshot_capacity: usize,
    pub journal_entries: usize,
    /// Cycles between snapshots.
    pub snapshot_every: u64,
}

impl Layout {
    /// For `app`'s state: its size now with room for what grows (options
    /// that fill, varint counters); the journal spans two snapshot periods
    /// and a margin, so the older snapshot still has its entries.
    pub fn for_app(app: &FlightApp, snapshot_every: u64) -> Self {
        let n = snapshot_bytes(app);
        let every = snapshot_every.max(1);
        Self { snapshot_capacity: n + n / 4 + 4096, journal_entries: 2 * every as usize + 4, snapshot_every: every }
    }

    fn first_frame_at(&self) -> usize {
        HEADER
    }
    fn slot_at(&self, i: usize) -> usize {
        HEADER + BLOCK + FRAME_CAPACITY + i * (BLOCK + self.snapshot_capacity)
    }
    fn entry_at(&self, cycle: u64) -> usize {
        self.slot_at(2) + (cycle as usize % self.journal_entries) * (BLOCK + ENTRY_CAPACITY)
    }

    /// Bytes of the region.
    pub fn region_bytes(&self) -> usize {
        self.entry_at(0) + self.journal_entries * (BLOCK + ENTRY_CAPACITY)
    }
}

/// The mission a region belongs to: a hash of the whole mission file as loaded.
pub use reference::mission::mission_hash;

fn get_u64(region: &[u8], at: usize) -> u64 {
    u64::from_le_bytes(region[at..at + 8].try_into().expect("8 bytes"))
}

fn put_u64(region: &mut [u8], at: usize, x: u64) {
    region[at..at + 8].copy_from_slice(&x.to_le_bytes());
}

/// Write a block at `at`: `save` into its payload, then its header
/// (cycle, length, CRC over both) — a block torn by a crash fails its CRC.
fn write_block(region: &mut [u8], at: usize, capacity: usize, cycle: u64, save: impl FnOnce(&mut Writer)) -> usize {
    let (head, body) = region[at..at + BLOCK + capacity].split_at_mut(BLOCK);
    put_u64(head, 16, 0);
    let mut w = Writer::new(body);
    save(&mut w);
    let n = w.finish().expect("the layout holds a block of this mission");
    put_u64(head, 0, cycle);
    put_u64(head, 8, n as u64);
    let mut h = crc32fast::Hasher::new();
    h.update(&head[..16]);
    h.update(&body[..n]);
    std::sync::atomic::compiler_fence(std::sync::atomic::Ordering::Release);
    put_u64(head, 16, h.finalize() as u64 | 1 << 32);
    n
}

/// A valid block at `at`: its cycle and payload.
fn read_block(region: &[u8], at: usize, capacity: usize) -> Option<(u64, &[u8])> {
    let head = &region[at..at + BLOCK];
    let (cycle, n, crc) = (get_u64(head, 0), get_u64(head, 8) as usize, get_u64(head, 16));
    if crc >> 32 != 1 || n > capacity {
        return None;
    }
    let body = &region[at + BLOCK..at + BLOCK + n];
    let mut h = crc32fast::Hasher::new();
    h.update(&head[..16]);
    h.update(body);
    (h.finalize() as u64 == crc & 0xffff_ffff).then_some((cycle, body))
}

/// One cycle's inputs.
#[derive(Clone, Copy, Debug)]
pub struct Entry<'a> {
    /// The link's counters after this cycle's frames were taken.
    pub link: Link,
    pub frame: Option<SensorFrame>,
    pub telecommands: &'a [Telecommand],
}

/// The checkpoint region of one mission, over the bytes the caller maps.
pub struct Checkpoint<'a> {
    region: &'a mut [u8],
    layout: Layout,
}

/// The size of `app`'s snapshot now (bytes): the whole flight state.
pub fn snapshot_bytes(app: &FlightApp) -> usize {
    let mut scratch = vec![0u8; 1 << 22];
    let mut w = Writer::new(&mut scratch);
    app.save(&mut w);
    w.finish().expect("a flight state fits 4 MiB")
}

impl<'a> Checkpoint<'a> {
    /// A fresh region for the mission (header and first frame; no
    /// snapshot, no journal entry).
    pub fn format(region: &'a mut [u8], layout: Layout, mission: u64, first: &SensorFrame) -> Self {
        assert_eq!(region.len(), layout.region_bytes(), "the region is mapped for its layout");
        region[..HEADER].fill(0);
        for i in 0..2 {
            let at = layout.slot_at(i);
            region[at..at + BLOCK].fill(0);
        }
        for c in 0..layout.journal_entries as u64 {
            let at = layout.entry_at(c);
            region[at..at + BLOCK].fill(0);
        }
        let mut c = Self { region, layout };
        write_block(c.region, layout.first_frame_at(), FRAME_CAPACITY, 0, |w| first.save(w));
        c.region[..8].copy_from_slice(&MAGIC);
        put_u64(c.region, 8, VERSION as u64);
        put_u64(c.region, 16, mission);
        put_u64(c.region, 24, layout.snapshot_capacity as u64);
        put_u64(c.region, 32, layout.journal_entries as u64);
        put_u64(c.region, 40, layout.snapshot_every);
        c.set_last_command_ns(0);
        c
    }

    /// A region [`Checkpoint::format`] prepared for `layout`.
    pub fn open(region: &'a mut [u8], layout: Layout) -> Self {
        assert_eq!(region.len(), layout.region_bytes(), "the region is mapped for its layout");
        Self { region, layout }
    }

    /// The inputs of the cycle `app` is about to run (before it runs); the entry's bytes.
    pub fn journal(&mut self, cycle: u64, e: &Entry) -> usize {
        let at = self.layout.entry_at(cycle);
        write_block(self.region, at, ENTRY_CAPACITY, cycle, |w| {
            e.link.save(w);
            e.frame.save(w);
            e.telecommands.len().min(MAX_TELECOMMANDS).save(w);
            e.telecommands.iter().take(MAX_TELECOMMANDS).for_each(|t| t.save(w));
        })
    }

    /// After a cycle: a snapshot when one is due. Returns its bytes (0 when none was due).
    pub fn snapshot(&mut self, app: &FlightApp) -> usize {
        let done = app.cycles_done();
        if !done.is_multiple_of(self.layout.snapshot_every) {
            return 0;
        }
        let slot = (done / self.layout.snapshot_every % 2) as usize;
        write_block(self.region, self.layout.slot_at(slot), self.layout.snapshot_capacity, done, |w| app.save(w))
    }

    /// The monotonic stamp of the last command sent (ns).
    pub fn set_last_command_ns(&mut self, ns: u64) {
        put_u64(self.region, 48, ns);
    }

    pub fn last_command_ns(region: &[u8]) -> u64 {
        get_u64(region, 48)
    }
}

/// A restored application and how it came back.
pub struct Restored {
    pub app: FlightApp,
    /// Cycles the snapshot had run, and the journal's cycles replayed after it.
    pub snapshot_cycle: u64,
    pub replayed: u64,
    /// When the last command before the crash was sent (monotonic ns).
    pub last_command_ns: u64,
    /// The region's layout (the restored process goes on writing into it).
    pub layout: Layout,
}

/// Check a region's header against this mission: its layout.
fn check_header(region: &[u8], mission: u64) -> Result<Layout, ColdStart> {
    if region.len() < HEADER || region[..8] != MAGIC {
        return Err(if region.iter().all(|&b| b == 0) { ColdStart::Missing } else { ColdStart::Layout(region.len()) });
    }
    let version = get_u64(region, 8) as u32;
    if version != VERSION {
        return Err(ColdStart::Version(version));
    }
    let found = get_u64(region, 16);
    if found != mission {
        return Err(ColdStart::OtherMission { found, expected: mission });
    }
    let layout = Layout {
        snapshot_capacity: get_u64(region, 24) as usize,
        journal_entries: get_u64(region, 32) as usize,
        snapshot_every: get_u64(region, 40),
    };
    // The header has no CRC of its own: every size is checked against the file's before it is used.
    let sane = layout.snapshot_capacity <= region.len() && (1..=region.len()).contains(&layout.journal_entries);
    if !sane || layout.snapshot_every == 0 || layout.region_bytes() != region.len() {
        return Err(ColdStart::Layout(region.len()));
    }
    Ok(layout)
}

/// Restore the mission's application from `region`: the cold one from the
/// first frame, the newer valid snapshot loaded, the journal replayed.
/// `live` is the frame the plant sends now: a region whose frames are
/// ahead of it is an earlier run's.
pub fn restore(
    region: &[u8],
    cfg: &LaunchConfig,
    model: OutputModel,
    live: &SensorFrame,
) -> Result<Restored, ColdStart> {
    let layout = check_header(region, mission_hash(cfg))?;
    let (_, body) = read_block(region, layout.first_frame_at(), FRAME_CAPACITY).ok_or(ColdStart::FirstFrame)?;
    let mut first = SensorFrame::default();
    load_all(&mut first, body)?;
    let mut app =
        FlightApp::new(cfg, model, Link::default(), first, false).map_err(|e| ColdStart::Build(e.to_string()))?;
    let snapshot = newest_snapshot(region, &layout, &mut app)?;
    let mut replayed = 0;
    while let Some((cycle, body)) = read_block(region, layout.entry_at(app.cycles_done()), ENTRY_CAPACITY) {
        if cycle != app.cycles_done() {
            break;
        }
        replay_entry(&mut app, body)?;
        replayed += 1;
    }
    let last = app.link.last_sequence().unwrap_or(first.header.sequence);
    if live.header.sequence < last {
        return Err(ColdStart::EarlierRun { checkpoint: last, live: live.header.sequence });
    }
    Ok(Restored {
        app,
        snapshot_cycle: snapshot.unwrap_or(0),
        replayed,
        last_command_ns: Checkpoint::last_command_ns(region),
        layout,
    })
}

/// Load the newer valid snapshot into `app`; None when there is none and
/// the journal starts at cycle 0 (then replaying it from the cold state
/// is exact).
fn newest_snapshot(region: &[u8], layout: &Layout, app: &mut FlightApp) -> Result<Option<u64>, ColdStart> {
    let mut slots: Vec<(u64, &[u8])> =
        (0..2).filter_map(|i| read_block(region, layout.slot_at(i), layout.snapshot_capacity)).collect();
    slots.sort_by_key(|s| std::cmp::Reverse(s.0));
    match slots.first() {
        Some(&(cycle, body)) => {
            load_all(app, body)?;
            if app.cycles_done() != cycle {
                return Err(ColdStart::Load(StateError::Shape("a snapshot's cycle")));
            }
            Ok(Some(cycle))
        }
        None if read_block(region, layout.entry_at(0), ENTRY_CAPACITY).is_some_and(|(c, _)| c == 0) => Ok(None),
        None => Err(ColdStart::NoSnapshot),
    }
}

fn load_all<T: State>(x: &mut T, body: &[u8]) -> Result<(), ColdStart> {
    let mut r = Reader::new(body);
    x.load(&mut r).map_err(ColdStart::Load)?;
    r.finish().map_err(ColdStart::Load)
}

fn replay_entry(app: &mut FlightApp, body: &[u8]) -> Result<(), ColdStart> {
    let mut r = Reader::new(body);
    let mut link = Link::default();
    let mut frame: Option<SensorFrame> = None;
    let mut n = 0usize;
    let err = ColdStart::Load;
    link.load(&mut r).map_err(err)?;
    frame.load(&mut r).map_err(err)?;
    n.load(&mut r).map_err(err)?;
    let mut tcs = [Telecommand::default(); MAX_TELECOMMANDS];
    if n > MAX_TELECOMMANDS {
        return Err(ColdStart::Load(StateError::Shape("a journal entry's telecommands")));
    }
    for t in tcs.iter_mut().take(n) {
        t.load(&mut r).map_err(err)?;
    }
    r.finish().map_err(err)?;
    app.replay(link, frame, &tcs[..n]);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_frame_of_the_largest_robot_fits_its_block() {
        let mut f = SensorFrame::zeroed(msgs::Dims::CAPACITY);
        f.header.robot = msgs::messages::RobotId::new(msgs::Dims::CAPACITY, u32::MAX);
        let mut buf = vec![0u8; FRAME_CAPACITY];
        let mut w = Writer::new(&mut buf);
        f.save(&mut w);
        let n = w.finish().expect("fits");
        let mut back = SensorFrame::default();
        let mut r = Reader::new(&buf[..n]);
        back.load(&mut r).unwrap();
        assert_eq!(back, f);
    }
}
