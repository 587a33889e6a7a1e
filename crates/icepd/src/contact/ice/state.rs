//! Checkpoint (de)serialisation of the ice–ice contact search state. Its own child module, so
//! the contact physics in `contact/ice.rs` stays untouched.
//!
//! The Verlet list and the positions it was built at are written as they are, not rebuilt on
//! resume: the next rebuild happens when a particle has moved half the skin since the last
//! one, and the list's order fixes the order in which contact forces are summed, so only the
//! very same list makes a resumed run bit-identical to an uninterrupted one.

use super::IceContact;
use crate::checkpoint::{CheckpointError, Decoder, Encoder};
use std::io::{self, Read, Write};

impl IceContact {
    pub fn write_state<W: Write>(&self, e: &mut Encoder<W>) -> io::Result<()> {
        e.u64(self.rebuilds)?;
        e.u64(self.pairs as u64)?;
        e.u64(self.broken_seen as u64)?;
        for k in 0..3 {
            e.reals(&self.built_at[k])?;
        }
        let flat: Vec<u32> = self.list.iter().flat_map(|&(i, j)| [i, j]).collect();
        e.u32s(&flat)
    }

    pub fn read_state<R: Read>(&mut self, d: &mut Decoder<R>) -> Result<(), CheckpointError> {
        self.rebuilds = d.u64()?;
        self.pairs = d.u64()? as usize;
        self.broken_seen = d.u64()? as usize;
        for k in 0..3 {
            d.reals_into(&mut self.built_at[k], "contact positions")?;
        }
        let n = self.built_at[0].len();
        let flat = d.u32s()?;
        if flat.len() % 2 != 0 || flat.iter().any(|&i| i as usize >= n) {
            return Err(CheckpointError::Corrupt("contact pair list".into()));
        }
        self.list = flat.chunks_exact(2).map(|p| (p[0], p[1])).collect();
        // Derived from the body's broken pairs: sorted again at the next rebuild.
        self.broken_sorted.clear();
        self.broken_tail.clear();
        self.grid = None;
        self.index = None;
        Ok(())
    }
}
