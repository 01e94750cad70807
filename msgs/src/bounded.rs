//! A fixed-capacity array that knows its length, the on-board messages'
//! per-robot arrays (an IDL `sequence<T, CAP>`): `repr(C)`, `Copy`, no
//! heap, so a message stays one zero-copy slot whatever the robot.
//!
//! `len` entries are the robot's; the rest stay `T::default()` (zero), so
//! two equal arrays are equal bit for bit. Serialized (postcard, JSON) as
//! a sequence of its `len` entries: a 14-DOF robot sends 14 numbers, not
//! the capacity. iceoryx2's `StaticVec` has the layout but not `Copy`
//! (it implements `Drop`), which the messages need (the lockstep loop and
//! the checkpoint copy them).

use iceoryx2::prelude::ZeroCopySend;
use serde::de::{Error as _, SeqAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::marker::PhantomData;
use std::ops::{Deref, DerefMut};

/// What a [`Bounded`] holds: plain data with a zero.
pub trait Item: ZeroCopySend + Copy + Default {}
impl<T: ZeroCopySend + Copy + Default> Item for T {}

#[repr(C)]
#[derive(Clone, Copy, PartialEq, ZeroCopySend)]
pub struct Bounded<T: Item, const CAP: usize> {
    len: u32,
    items: [T; CAP],
}

impl<T: Item, const CAP: usize> Bounded<T, CAP> {
    /// `len` entries of `T::default()`, or `None` past the capacity.
    pub fn zeroed(len: usize) -> Option<Self> {
        (len <= CAP).then(|| Self { len: len as u32, items: [T::default(); CAP] })
    }

    /// A copy of `s`, or `None` past the capacity.
    pub fn from_slice(s: &[T]) -> Option<Self> {
        let mut b = Self::zeroed(s.len())?;
        b.items[..s.len()].copy_from_slice(s);
        Some(b)
    }

    /// The capacity, filled with `T::default()` (a schema's sample).
    pub fn full() -> Self {
        Self { len: CAP as u32, items: [T::default(); CAP] }
    }

    pub const CAPACITY: usize = CAP;

    /// Its `len` entries (a shared-memory slot may hold any `len`: never
    /// more than the capacity).
    pub fn as_slice(&self) -> &[T] {
        &self.items[..(self.len as usize).min(CAP)]
    }

    pub fn as_mut_slice(&mut self) -> &mut [T] {
        &mut self.items[..(self.len as usize).min(CAP)]
    }

    /// Whether the entries past `len` are all `T::default()`: a decoded or
    /// received array always is; a shared-memory slot written by a process
    /// that broke the contract might not be.
    pub fn is_canonical(&self) -> bool
    where
        T: PartialEq,
    {
        self.len as usize <= CAP && self.items[self.len as usize..].iter().all(|x| *x == T::default())
    }
}

impl<T: Item, const CAP: usize> Default for Bounded<T, CAP> {
    fn default() -> Self {
        Self { len: 0, items: [T::default(); CAP] }
    }
}

impl<T: Item, const CAP: usize> Deref for Bounded<T, CAP> {
    type Target = [T];
    fn deref(&self) -> &[T] {
        self.as_slice()
    }
}

impl<T: Item, const CAP: usize> DerefMut for Bounded<T, CAP> {
    fn deref_mut(&mut self) -> &mut [T] {
        self.as_mut_slice()
    }
}

/// An array of the robot's length; one longer than the capacity does not compile.
impl<T: Item, const M: usize, const CAP: usize> From<[T; M]> for Bounded<T, CAP> {
    fn from(a: [T; M]) -> Self {
        const { assert!(M <= CAP, "an array longer than the Bounded's capacity") };
        let mut b = Self { len: M as u32, items: [T::default(); CAP] };
        b.items[..M].copy_from_slice(&a);
        b
    }
}

impl<'a, T: Item, const CAP: usize> IntoIterator for &'a Bounded<T, CAP> {
    type Item = &'a T;
    type IntoIter = std::slice::Iter<'a, T>;
    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

impl<T: Item + std::fmt::Debug, const CAP: usize> std::fmt::Debug for Bounded<T, CAP> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.iter()).finish()
    }
}

impl<T: Item + Serialize, const CAP: usize> Serialize for Bounded<T, CAP> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        (**self).serialize(s)
    }
}

struct BoundedVisitor<T, const CAP: usize>(PhantomData<T>);

impl<'de, T: Item + Deserialize<'de>, const CAP: usize> Visitor<'de> for BoundedVisitor<T, CAP> {
    type Value = Bounded<T, CAP>;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(f, "a sequence of at most {CAP} entries")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
        let mut b = Bounded::default();
        while let Some(x) = seq.next_element()? {
            let i = b.len as usize;
            if i == CAP {
                return Err(A::Error::custom(format_args!("more than the capacity of {CAP} entries")));
            }
            b.items[i] = x;
            b.len += 1;
        }
        Ok(b)
    }
}

impl<'de, T: Item + Deserialize<'de>, const CAP: usize> Deserialize<'de> for Bounded<T, CAP> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_seq(BoundedVisitor::<T, CAP>(PhantomData))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    type B = Bounded<f64, 8>;

    proptest! {
        #[test]
        fn postcard_and_json_round_trip_bit_for_bit(v in prop::collection::vec(any::<f64>(), 0..=8)) {
            let b = B::from_slice(&v).unwrap();
            let back: B = postcard::from_bytes(&postcard::to_stdvec(&b).unwrap()).unwrap();
            prop_assert_eq!(back.len(), v.len());
            prop_assert!(back.iter().zip(&v).all(|(a, b)| a.to_bits() == b.to_bits()));
            prop_assert!(back.is_canonical());
        }
    }

    #[test]
    fn encodes_its_length_not_its_capacity() {
        let b = B::from_slice(&[1.0, 2.0]).unwrap();
        assert_eq!(postcard::to_stdvec(&b).unwrap().len(), 1 + 2 * 8);
        assert_eq!(format!("{b:?}"), "[1.0, 2.0]");
    }

    #[test]
    fn refuses_past_its_capacity() {
        assert!(B::from_slice(&[0.0; 9]).is_none());
        assert!(B::zeroed(9).is_none());
        let nine = postcard::to_stdvec(&[1.0f64; 9].as_slice()).unwrap();
        let e = postcard::from_bytes::<B>(&nine).unwrap_err();
        assert!(matches!(e, postcard::Error::SerdeDeCustom), "{e:?}");
    }

    #[test]
    fn a_slot_with_a_wild_length_reads_as_its_capacity() {
        let mut b = B::full();
        b.len = 1000;
        assert_eq!((b.len(), b.as_slice().len(), b.as_mut_slice().len()), (8, 8, 8));
        assert!(!b.is_canonical());
    }
}
