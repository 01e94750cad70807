//! What the truth side tells the ground about the running mission
//! (docs/design/robot.md §5): the mission file's hash, the nominal energy
//! (CIF's denominator, which only the truth side computes) and how the
//! outputs are named, so a ground station shows the running mission, not
//! its own copy of a mission file. Published by the plant at start and
//! every second on `sffr/<instance>/mission` (history 1: a late
//! subscriber gets the newest), and over the off-board link.

use crate::messages::Header;
use crate::{Bounded, EE_MAX, N_MAX};
use iceoryx2::prelude::ZeroCopySend;
use serde::{Deserialize, Serialize};

/// Bytes of an output's name (UTF-8, zero-padded).
pub const NAME_BYTES: usize = 24;
/// Bytes of a figure panel's title (UTF-8, zero-padded).
pub const TITLE_BYTES: usize = 32;
/// Panels of the desired-trajectory figure, at most.
pub const PANELS_MAX: usize = 8;

/// One output row: its name (`roll`, `EE1 x`, `θ7`) and unit (`rad`, `m`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize)]
pub struct OutputLabel {
    pub name: [u8; NAME_BYTES],
    pub unit: [u8; 4],
}

/// Rows `first..end` drawn in one panel, under `title`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize)]
pub struct Panel {
    pub first: u16,
    pub end: u16,
    pub title: [u8; TITLE_BYTES],
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, Serialize, Deserialize)]
#[type_name("sffr.MissionInfo.v4")]
pub struct MissionInfo {
    /// The truth side's robot; `sim_time_s` the mission time when sent.
    pub header: Header,
    /// `reference::mission::mission_hash` of the mission file as loaded
    /// (with its `--set`s): the value the flight's telemetry names.
    pub mission_hash: u64,
    /// The nominal motion's energy on the true robot (J).
    pub nominal_energy_j: f64,
    /// The mission's length (s).
    pub duration_s: f64,
    /// One per output row, the robot's `dof` of them.
    pub outputs: Bounded<OutputLabel, N_MAX>,
    pub panels: Bounded<Panel, PANELS_MAX>,
    /// Capture: per end-effector the first of its three position rows
    /// after release; empty on sine.
    pub end_effector_rows: Bounded<u16, EE_MAX>,
}

impl MissionInfo {
    /// The next one to send under `header` (its sequence this info's own,
    /// counted from 0 apart from the sender's other messages).
    pub fn stamped(&mut self, header: Header) -> Self {
        let sequence = self.header.sequence;
        self.header = Header { sequence: sequence + 1, ..header };
        Self { header: Header { sequence, ..header }, ..*self }
    }

    /// One label per output of its header's robot, every row index within
    /// it, nothing past the lengths.
    pub fn has_shape(&self) -> bool {
        self.header.robot.dims().is_some_and(|d| {
            let rows = d.dof as u16;
            self.outputs.len() == d.dof
                && self.end_effector_rows.len() <= d.end_effectors
                && self.panels.iter().all(|p| p.first < p.end && p.end <= rows)
                && self.end_effector_rows.iter().all(|&r| r + 3 <= rows)
                && self.outputs.is_canonical()
                && self.panels.is_canonical()
                && self.end_effector_rows.is_canonical()
        })
    }
}

/// `s` in `K` zero-padded bytes, cut at a character boundary if longer.
pub fn fixed_text<const K: usize>(s: &str) -> [u8; K] {
    let mut end = s.len().min(K);
    while !s.is_char_boundary(end) {
        end -= 1;
    }
    let mut out = [0u8; K];
    out[..end].copy_from_slice(&s.as_bytes()[..end]);
    out
}

/// The text of zero-padded bytes (invalid UTF-8 replaced).
pub fn text_of(bytes: &[u8]) -> String {
    let end = bytes.iter().position(|&b| b == 0).unwrap_or(bytes.len());
    String::from_utf8_lossy(&bytes[..end]).into_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_round_trips_and_cuts_at_a_character() {
        assert_eq!(text_of(&fixed_text::<24>("θ7")), "θ7");
        // "θ" is two bytes: a cut inside it drops it whole.
        assert_eq!(text_of(&fixed_text::<2>("aθ")), "a");
        assert_eq!(text_of(&fixed_text::<4>("joints 7-12")), "join");
    }
}
