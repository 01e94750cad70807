//! The state codec of the flight's warm-restart checkpoints: what changes
//! in a value during a mission, written into a byte buffer and read back
//! into a value built from the same mission file. Fixed layout in field
//! order, little-endian, no allocation on either side, nothing
//! self-describing: the checkpoint's header (version, mission) says what
//! the bytes are, and a length or shape that differs on reading is an error,
//! never a partial value the caller keeps.
//!
//! A type lists its changing fields once, with [`state_fields!`](crate::state_fields); what it
//! derives from the mission file is left out (the cold constructor rebuilds
//! it). Types of the contract (`msgs`) go through their serde form
//! ([`save_serde`], [`load_serde`], postcard).

use msgs::summary::Fallbacks;
use nalgebra::{DMatrix, DVector, SMatrix};
use serde::de::DeserializeOwned;
use serde::Serialize;

/// Why saved state could not be read back.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum StateError {
    #[error("the state ends early (at byte {0})")]
    Truncated(usize),
    #[error("the state does not fit its {0}-byte buffer")]
    Overflow(usize),
    #[error("the state's shape differs from this mission's: {0}")]
    Shape(&'static str),
}

/// Writes state into a fixed buffer; once it overflows it writes nothing
/// more and [`Writer::finish`] says so.
pub struct Writer<'a> {
    buf: &'a mut [u8],
    at: usize,
    overflow: bool,
}

impl<'a> Writer<'a> {
    pub fn new(buf: &'a mut [u8]) -> Self {
        Self { buf, at: 0, overflow: false }
    }

    /// Where the next byte goes, or None (overflowed).
    fn room(&mut self, n: usize) -> Option<&mut [u8]> {
        if self.overflow || self.at + n > self.buf.len() {
            self.overflow = true;
            return None;
        }
        let s = &mut self.buf[self.at..self.at + n];
        self.at += n;
        Some(s)
    }

    pub fn bytes(&mut self, b: &[u8]) {
        if let Some(d) = self.room(b.len()) {
            d.copy_from_slice(b);
        }
    }

    pub fn u64(&mut self, x: u64) {
        self.bytes(&x.to_le_bytes());
    }

    pub fn f64s(&mut self, xs: &[f64]) {
        if let Some(d) = self.room(8 * xs.len()) {
            for (c, x) in d.chunks_exact_mut(8).zip(xs) {
                c.copy_from_slice(&x.to_bits().to_le_bytes());
            }
        }
    }

    /// The bytes written, or the overflow.
    pub fn finish(self) -> Result<usize, StateError> {
        if self.overflow {
            Err(StateError::Overflow(self.buf.len()))
        } else {
            Ok(self.at)
        }
    }
}

/// Reads state back, bounds-checked.
pub struct Reader<'a> {
    buf: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    pub fn new(buf: &'a [u8]) -> Self {
        Self { buf, at: 0 }
    }

    pub fn bytes(&mut self, n: usize) -> Result<&'a [u8], StateError> {
        let s = self.buf.get(self.at..self.at + n).ok_or(StateError::Truncated(self.at))?;
        self.at += n;
        Ok(s)
    }

    pub fn u64(&mut self) -> Result<u64, StateError> {
        let b = self.bytes(8)?;
        Ok(u64::from_le_bytes(b.try_into().expect("8 bytes")))
    }

    pub fn f64s(&mut self, out: &mut [f64]) -> Result<(), StateError> {
        let b = self.bytes(8 * out.len())?;
        for (x, c) in out.iter_mut().zip(b.chunks_exact(8)) {
            *x = f64::from_bits(u64::from_le_bytes(c.try_into().expect("8 bytes")));
        }
        Ok(())
    }

    /// Every byte read: anything left over means another layout.
    pub fn finish(self) -> Result<(), StateError> {
        if self.at == self.buf.len() {
            Ok(())
        } else {
            Err(StateError::Shape("bytes left over"))
        }
    }
}

/// A value whose changing state is saved and loaded in place.
pub trait State {
    fn save(&self, w: &mut Writer);
    /// Overwrite this value's changing state; on an error the value is
    /// partly overwritten and must be dropped.
    fn load(&mut self, r: &mut Reader) -> Result<(), StateError>;

    /// A run of values (arrays, lists): one at a time unless the type
    /// writes a run at once (f64: one copy).
    fn save_all(xs: &[Self], w: &mut Writer)
    where
        Self: Sized,
    {
        xs.iter().for_each(|x| x.save(w));
    }

    fn load_all(xs: &mut [Self], r: &mut Reader) -> Result<(), StateError>
    where
        Self: Sized,
    {
        xs.iter_mut().try_for_each(|x| x.load(r))
    }
}

/// `impl State` over the listed fields, in order. The fields not saved
/// are named after `unsaved`: constant during a mission (gains, sizes,
/// what the mission file gives again), scratch rewritten every cycle, or
/// this process's own timing. Every field is in one list or the other,
/// checked at compile time: a field added to the type and to neither list
/// does not compile, so it cannot silently go unsaved.
///
/// ```compile_fail
/// struct Filter { gain: f64, state: f64 }
/// // `state` is neither saved nor declared unsaved: does not compile.
/// reference::state_fields!(Filter { } unsaved { gain });
/// ```
///
/// ```
/// struct Filter { gain: f64, state: f64 }
/// reference::state_fields!(Filter { state } unsaved { gain });
/// ```
#[macro_export]
macro_rules! state_fields {
    ($($t:ident)::+ { $($f:ident),* $(,)? } $(unsaved { $($c:ident),* $(,)? })?) => {
        impl $crate::state::State for $($t)::+ {
            #[allow(unused_variables)]
            fn save(&self, w: &mut $crate::state::Writer) {
                // Exhaustive: every field saved or declared unsaved.
                let $($t)::+ { $($f: _,)* $($($c: _,)*)? } = self;
                $( $crate::state::State::save(&self.$f, w); )*
            }
            #[allow(unused_variables)]
            fn load(&mut self, r: &mut $crate::state::Reader) -> Result<(), $crate::state::StateError> {
                $( $crate::state::State::load(&mut self.$f, r)?; )*
                Ok(())
            }
        }
    };
}

impl State for f64 {
    fn save(&self, w: &mut Writer) {
        w.u64(self.to_bits());
    }
    fn load(&mut self, r: &mut Reader) -> Result<(), StateError> {
        *self = f64::from_bits(r.u64()?);
        Ok(())
    }
    fn save_all(xs: &[Self], w: &mut Writer) {
        w.f64s(xs);
    }
    fn load_all(xs: &mut [Self], r: &mut Reader) -> Result<(), StateError> {
        r.f64s(xs)
    }
}

impl State for u64 {
    fn save(&self, w: &mut Writer) {
        w.u64(*self);
    }
    fn load(&mut self, r: &mut Reader) -> Result<(), StateError> {
        *self = r.u64()?;
        Ok(())
    }
}

impl State for u8 {
    fn save(&self, w: &mut Writer) {
        w.bytes(&[*self]);
    }
    fn load(&mut self, r: &mut Reader) -> Result<(), StateError> {
        *self = r.bytes(1)?[0];
        Ok(())
    }
}

impl State for u32 {
    fn save(&self, w: &mut Writer) {
        w.u64(*self as u64);
    }
    fn load(&mut self, r: &mut Reader) -> Result<(), StateError> {
        *self = u32::try_from(r.u64()?).map_err(|_| StateError::Shape("u32 out of range"))?;
        Ok(())
    }
}

impl State for u16 {
    fn save(&self, w: &mut Writer) {
        w.u64(*self as u64);
    }
    fn load(&mut self, r: &mut Reader) -> Result<(), StateError> {
        *self = u16::try_from(r.u64()?).map_err(|_| StateError::Shape("u16 out of range"))?;
        Ok(())
    }
}

impl State for usize {
    fn save(&self, w: &mut Writer) {
        w.u64(*self as u64);
    }
    fn load(&mut self, r: &mut Reader) -> Result<(), StateError> {
        *self = usize::try_from(r.u64()?).map_err(|_| StateError::Shape("usize out of range"))?;
        Ok(())
    }
}

impl State for bool {
    fn save(&self, w: &mut Writer) {
        w.u64(*self as u64);
    }
    fn load(&mut self, r: &mut Reader) -> Result<(), StateError> {
        *self = match r.u64()? {
            0 => false,
            1 => true,
            _ => return Err(StateError::Shape("bool not 0 or 1")),
        };
        Ok(())
    }
}

impl<T: State, const K: usize> State for [T; K] {
    fn save(&self, w: &mut Writer) {
        T::save_all(self, w);
    }
    fn load(&mut self, r: &mut Reader) -> Result<(), StateError> {
        T::load_all(self, r)
    }
}

impl<A: State, B: State> State for (A, B) {
    fn save(&self, w: &mut Writer) {
        self.0.save(w);
        self.1.save(w);
    }
    fn load(&mut self, r: &mut Reader) -> Result<(), StateError> {
        self.0.load(r)?;
        self.1.load(r)
    }
}

/// A value that may be absent: a flag, then the value. Loading a present
/// value into an absent one starts from `T::default()`.
impl<T: State + Default> State for Option<T> {
    fn save(&self, w: &mut Writer) {
        self.is_some().save(w);
        if let Some(x) = self {
            x.save(w);
        }
    }
    fn load(&mut self, r: &mut Reader) -> Result<(), StateError> {
        let mut some = false;
        some.load(r)?;
        if some {
            self.get_or_insert_with(T::default).load(r)
        } else {
            *self = None;
            Ok(())
        }
    }
}

impl<T: State + ?Sized> State for Box<T> {
    fn save(&self, w: &mut Writer) {
        (**self).save(w);
    }
    fn load(&mut self, r: &mut Reader) -> Result<(), StateError> {
        (**self).load(r)
    }
}

/// The length a collection's `save` wrote first.
fn saved_len(r: &mut Reader) -> Result<usize, StateError> {
    let mut n = 0usize;
    n.load(r)?;
    Ok(n)
}

/// As many elements as the mission file gives (the length is checked, never changed).
impl<T: State> State for Vec<T> {
    fn save(&self, w: &mut Writer) {
        self.len().save(w);
        T::save_all(self, w);
    }
    fn load(&mut self, r: &mut Reader) -> Result<(), StateError> {
        if saved_len(r)? != self.len() {
            return Err(StateError::Shape("a list's length"));
        }
        T::load_all(self, r)
    }
}

/// Its length, then its entries: a checkpoint is restored into the same
/// robot (the header's `RobotId` is checked), so the length is its.
impl<T, const CAP: usize> State for msgs::Bounded<T, CAP>
where
    T: State + msgs::bounded::Item,
{
    fn save(&self, w: &mut Writer) {
        self.len().save(w);
        T::save_all(self, w);
    }
    fn load(&mut self, r: &mut Reader) -> Result<(), StateError> {
        *self = msgs::Bounded::zeroed(saved_len(r)?).ok_or(StateError::Shape("an array past its capacity"))?;
        T::load_all(self, r)
    }
}

impl<const R: usize, const C: usize> State for SMatrix<f64, R, C> {
    fn save(&self, w: &mut Writer) {
        w.f64s(self.as_slice());
    }
    fn load(&mut self, r: &mut Reader) -> Result<(), StateError> {
        r.f64s(self.as_mut_slice())
    }
}

/// `impl State` for a fixed-capacity dense type: its size `n` (`$n`), then
/// its entries; loaded at the size saved (a checkpoint is restored into
/// the same robot, the header's `RobotId` checked).
macro_rules! dense_state {
    ($t:ty, $n:ident, $what:literal) => {
        impl State for $t {
            fn save(&self, w: &mut Writer) {
                self.$n().save(w);
                w.f64s(self.as_slice());
            }
            fn load(&mut self, r: &mut Reader) -> Result<(), StateError> {
                let n = saved_len(r)?;
                if n > msgs::N_MAX {
                    return Err(StateError::Shape(concat!($what, " past its capacity")));
                }
                *self = Self::zeros(n);
                r.f64s(self.as_mut_slice())
            }
        }
    };
}
dense_state!(crate::dense::VecN, len, "a vector");
dense_state!(crate::dense::MatN, n, "a matrix");

impl State for DVector<f64> {
    fn save(&self, w: &mut Writer) {
        self.len().save(w);
        w.f64s(self.as_slice());
    }
    fn load(&mut self, r: &mut Reader) -> Result<(), StateError> {
        if saved_len(r)? != self.len() {
            return Err(StateError::Shape("a vector's length"));
        }
        r.f64s(self.as_mut_slice())
    }
}

impl State for DMatrix<f64> {
    fn save(&self, w: &mut Writer) {
        self.nrows().save(w);
        self.ncols().save(w);
        w.f64s(self.as_slice());
    }
    fn load(&mut self, r: &mut Reader) -> Result<(), StateError> {
        let (mut rows, mut cols) = (0usize, 0usize);
        rows.load(r)?;
        cols.load(r)?;
        if (rows, cols) != self.shape() {
            return Err(StateError::Shape("a matrix's dimensions"));
        }
        r.f64s(self.as_mut_slice())
    }
}

/// Save a contract type in its serde form (postcard, straight into the
/// buffer), its length first.
pub fn save_serde<T: Serialize>(x: &T, w: &mut Writer) {
    let start = w.at;
    if w.overflow || start + 8 > w.buf.len() {
        w.overflow = true;
        return;
    }
    match postcard::to_slice(x, &mut w.buf[start + 8..]) {
        Ok(b) => {
            let n = b.len();
            w.buf[start..start + 8].copy_from_slice(&(n as u64).to_le_bytes());
            w.at = start + 8 + n;
        }
        Err(_) => w.overflow = true,
    }
}

/// Load what [`save_serde`] wrote.
pub fn load_serde<T: DeserializeOwned>(x: &mut T, r: &mut Reader) -> Result<(), StateError> {
    let mut n = 0usize;
    n.load(r)?;
    *x = postcard::from_bytes(r.bytes(n)?).map_err(|_| StateError::Shape("a message's serde form"))?;
    Ok(())
}

/// `impl State` through the serde form, for contract types.
#[macro_export]
macro_rules! state_serde {
    ($($t:ty),* $(,)?) => {
        $(impl $crate::state::State for $t {
            fn save(&self, w: &mut $crate::state::Writer) {
                $crate::state::save_serde(self, w)
            }
            fn load(&mut self, r: &mut $crate::state::Reader) -> Result<(), $crate::state::StateError> {
                $crate::state::load_serde(self, r)
            }
        })*
    };
}

state_serde!(Fallbacks, msgs::telecommand::CommandCounters, msgs::telecommand::Telecommand);

// The messages a checkpoint holds every cycle, field by field (their
// arrays copied whole): a frame is journaled each cycle.
state_fields!(msgs::messages::RobotId { dof, joints, end_effectors, layout_crc });
state_fields!(msgs::messages::Header { schema_version, robot, sequence, sim_time_s, sender_mono_ns });
state_fields!(msgs::Measurement {
    time_s,
    base_position_m,
    base_quat_xyzw,
    base_twist,
    joint_angle_rad,
    joint_rate_radps,
    ee_position_m,
    ee_velocity_mps,
    ee_quat_xyzw,
    ee_rate_radps,
    target_rel_position_m,
    target_rel_velocity_mps,
    applied,
    energy_j,
    thruster_impulse_ns,
    switches,
});
state_fields!(msgs::messages::SensorFrame { header, measurement, energy_per_actuator_j, rejected_commands });
state_fields!(msgs::messages::ActuatorCommand { header, command, mode, sensor_sequence });

state_fields!(crate::types::Desired { q, qd, qdd });
state_fields!(msgs::summary::Restart { sim_time_s, cycle, snapshot_cycle, replayed_cycles, outage_ms, frames_missed });

impl State for crate::types::ArmOutputs {
    fn save(&self, w: &mut Writer) {
        (*self == crate::types::ArmOutputs::EndEffectors).save(w);
    }
    fn load(&mut self, r: &mut Reader) -> Result<(), StateError> {
        let mut ee = false;
        ee.load(r)?;
        *self = if ee { crate::types::ArmOutputs::EndEffectors } else { crate::types::ArmOutputs::Joints };
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[derive(Default, Debug, PartialEq)]
    struct Sample {
        a: f64,
        v: Vec<u64>,
        m: DMatrix<f64>,
        o: Option<SMatrix<f64, 3, 1>>,
        b: bool,
    }
    state_fields!(Sample { a, v, m, o, b });

    fn sample(a: f64, k: u64, o: bool) -> Sample {
        Sample {
            a,
            v: vec![k, k + 1],
            m: DMatrix::from_fn(2, 3, |i, j| a * (i + 10 * j) as f64),
            o: o.then(|| SMatrix::<f64, 3, 1>::new(a, -a, 1.0)),
            b: o,
        }
    }

    proptest! {
        /// What is saved loads back bit for bit, and every shorter buffer is an error.
        #[test]
        fn round_trip_is_exact(a in proptest::num::f64::ANY, k in 0u64..u64::MAX - 1, o: bool, cut in 1usize..64) {
            let x = sample(a, k, o);
            let mut buf = [0u8; 256];
            let mut w = Writer::new(&mut buf);
            x.save(&mut w);
            let n = w.finish().unwrap();
            let mut y = sample(0.0, 0, !o);
            let mut r = Reader::new(&buf[..n]);
            y.load(&mut r).unwrap();
            r.finish().unwrap();
            prop_assert_eq!(x.a.to_bits(), y.a.to_bits());
            prop_assert_eq!(&x.v, &y.v);
            prop_assert_eq!(x.o.is_some(), y.o.is_some());
            prop_assert!(x.m.iter().zip(y.m.iter()).all(|(p, q)| p.to_bits() == q.to_bits()));
            let mut z = sample(0.0, 0, o);
            prop_assert!(z.load(&mut Reader::new(&buf[..n.saturating_sub(cut)])).is_err());
        }
    }

    /// Every field of a message with its own value: each number of its
    /// serde form replaced by a counter.
    fn distinct<T: Serialize + DeserializeOwned + Default>() -> T {
        fn fill(v: &mut serde_json::Value, k: &mut u64) {
            match v {
                serde_json::Value::Number(_) => {
                    *k += 1;
                    *v = serde_json::json!(*k);
                }
                serde_json::Value::Array(a) => a.iter_mut().for_each(|x| fill(x, k)),
                serde_json::Value::Object(o) => o.values_mut().for_each(|x| fill(x, k)),
                _ => {}
            }
        }
        let mut v = serde_json::to_value(T::default()).unwrap();
        fill(&mut v, &mut 0);
        serde_json::from_value(v).unwrap()
    }

    fn round_trip<T: State + Serialize + DeserializeOwned + Default + PartialEq + std::fmt::Debug>() {
        let x: T = distinct();
        let mut buf = [0u8; 4096];
        let mut w = Writer::new(&mut buf);
        x.save(&mut w);
        let n = w.finish().unwrap();
        let mut y = T::default();
        let mut r = Reader::new(&buf[..n]);
        y.load(&mut r).unwrap();
        r.finish().unwrap();
        assert_eq!(x, y);
    }

    /// A field left out of a message's list would come back as its default.
    #[test]
    fn the_messages_a_checkpoint_holds_come_back_whole() {
        round_trip::<msgs::messages::SensorFrame>();
        round_trip::<msgs::messages::ActuatorCommand>();
        round_trip::<msgs::Measurement>();
        round_trip::<msgs::telecommand::Telecommand>();
        round_trip::<msgs::summary::Restart>();
    }

    #[test]
    fn another_shape_is_refused() {
        let x = sample(1.0, 2, true);
        let mut buf = [0u8; 256];
        let mut w = Writer::new(&mut buf);
        x.save(&mut w);
        let n = w.finish().unwrap();
        let mut y = sample(1.0, 2, true);
        y.v.push(9);
        assert_eq!(y.load(&mut Reader::new(&buf[..n])), Err(StateError::Shape("a list's length")));
        let mut small = [0u8; 8];
        let mut w = Writer::new(&mut small);
        x.save(&mut w);
        assert_eq!(w.finish(), Err(StateError::Overflow(8)));
    }
}
