//! f64 fields serialised as their IEEE-754 bit patterns (u64), so that a saved accumulator
//! (a campaign checkpoint) comes back bit for bit, infinities and NaN included.

use serde::{Deserialize, Deserializer, Serializer};

/// The bits of `x`.
pub fn serialize<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_u64(x.to_bits())
}

/// `x` from its bits.
pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    u64::deserialize(d).map(f64::from_bits)
}
