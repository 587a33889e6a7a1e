//! Checkpoint files: the complete state of a run, written atomically, to resume it.
//!
//! Format (all integers and floats little-endian):
//!
//! | bytes | field |
//! | --- | --- |
//! | 8 | magic `ICEPDCKP` |
//! | 4 | format version ([`VERSION`]) |
//! | 4 | bytes per `Real` (4 for the default build, 8 with `--features f64`) |
//! | 8 | [`Scenario::physics_hash`](crate::scenario::Scenario::physics_hash) of the run |
//! | 8 | payload length in bytes |
//! | 4 | CRC-32 of the payload |
//! | … | payload: sections written by `Simulation` and its parts, in a fixed order |
//!
//! A hand-written format rather than serde + bincode/postcard: the state is a few large flat
//! arrays (fields, bond bits) that are streamed as raw little-endian words straight from the
//! kernel's own storage, with no intermediate copy of gigabyte-sized state, and the layout is
//! fixed here in one place, independent of a serialisation crate's encoding across versions.
//! The header can be read on its own, so a resume is refused (changed scenario, other
//! version, other precision) before any state is touched, and the CRC catches a damaged file
//! before it is applied.

use crate::bonds::Real;
use std::fs::File;
use std::io::{self, BufReader, Read, Seek, SeekFrom, Write};
use std::path::Path;

pub const MAGIC: [u8; 8] = *b"ICEPDCKP";
/// Version of the payload layout; bumped whenever what is written changes. Version 2 appends
/// the energy of the bonds broken so far (one f64) to version 1's payload; version 3 the
/// energy drag, damping, crushing, hull friction and the rebound limit dissipated (five f64);
/// version 4 the structure's work on the fixed edges' held particles (one f64); version 5 the
/// added mass shed (one f64); version 6 the hull panels' maxima since the last load row (a
/// count, then side, pressure, force and area per panel size); version 7 the most downward
/// vertical load so far (one f64); version 8 a compliant structure's mount state (18 f64) and
/// its offsets and x velocity at the load rows (three f64 series), written only for a scenario with a mount;
/// version 9 the energy the ice–ice friction dissipated (one f64); version 10 the ice load's
/// moment about the structure's origin, summed since the last load row and at each row (per
/// axis one f64 and one series, at the end).
pub const VERSION: u32 = 10;
/// The oldest version this build still reads (a version-1 checkpoint resumes with the broken
/// bonds' energy unknown, versions 1 to 3 with the dissipated energy unknown, versions 1 to 6
/// with the most downward vertical load unknown, versions 1 to 9 with the load's moment
/// unknown until the first row after the resume).
pub const OLDEST_READABLE: u32 = 1;
const HEADER_LEN: u64 = 8 + 4 + 4 + 8 + 8 + 4;

/// Why a checkpoint cannot be written or used.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    #[error("i/o: {0}")]
    Io(#[from] io::Error),
    #[error("not an icepd checkpoint (bad magic bytes)")]
    NotACheckpoint,
    #[error("checkpoint format version {found}; this icepd reads versions {OLDEST_READABLE} to {VERSION}")]
    Version { found: u32 },
    #[error(
        "checkpoint holds {found}-byte reals; this build uses {expected}-byte reals (f64 feature)"
    )]
    Precision { found: u32, expected: u32 },
    #[error("checkpoint is damaged: {0}")]
    Corrupt(String),
    #[error("checkpoint does not fit this run: {0}")]
    Mismatch(String),
}

/// What the header says.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Header {
    pub version: u32,
    pub real_bytes: u32,
    pub scenario_hash: u64,
    pub payload_len: u64,
    pub crc: u32,
}

/// Reads and checks the header (magic, version, precision) without reading the payload.
pub fn read_header(path: &Path) -> Result<Header, CheckpointError> {
    let mut f = File::open(path)?;
    read_header_from(&mut f)
}

fn read_header_from(f: &mut impl Read) -> Result<Header, CheckpointError> {
    let mut h = [0u8; HEADER_LEN as usize];
    f.read_exact(&mut h).map_err(|e| match e.kind() {
        io::ErrorKind::UnexpectedEof => CheckpointError::NotACheckpoint,
        _ => e.into(),
    })?;
    if h[..8] != MAGIC {
        return Err(CheckpointError::NotACheckpoint);
    }
    let u32_at = |o: usize| u32::from_le_bytes(h[o..o + 4].try_into().expect("4 bytes"));
    let u64_at = |o: usize| u64::from_le_bytes(h[o..o + 8].try_into().expect("8 bytes"));
    let header = Header {
        version: u32_at(8),
        real_bytes: u32_at(12),
        scenario_hash: u64_at(16),
        payload_len: u64_at(24),
        crc: u32_at(32),
    };
    if !(OLDEST_READABLE..=VERSION).contains(&header.version) {
        return Err(CheckpointError::Version {
            found: header.version,
        });
    }
    let expected = std::mem::size_of::<Real>() as u32;
    if header.real_bytes != expected {
        return Err(CheckpointError::Precision {
            found: header.real_bytes,
            expected,
        });
    }
    Ok(header)
}

/// The header, the program version and the resolved scenario (physics part) a checkpoint was
/// written with, read without the rest of the payload (to refuse a resume early and say why).
pub fn read_identity(path: &Path) -> Result<(Header, String, String), CheckpointError> {
    let (header, mut d) = open_payload(path)?;
    let version = d.str()?;
    let toml = d.str()?;
    Ok((header, version, toml))
}

/// The checked header and a decoder at the start of the payload, without the CRC pass of
/// [`load`]: for reading the first fields of a checkpoint cheaply.
pub fn open_payload(path: &Path) -> Result<(Header, Decoder<BufReader<File>>), CheckpointError> {
    let mut f = BufReader::new(File::open(path)?);
    let header = read_header_from(&mut f)?;
    let len = header.payload_len;
    Ok((header, Decoder::new(f, len)))
}

/// Checks that the file is whole: its length is the header's and its payload's CRC matches.
pub fn verify(path: &Path) -> Result<Header, CheckpointError> {
    let mut f = BufReader::with_capacity(1 << 16, File::open(path)?);
    let header = read_header_from(&mut f)?;
    check_payload(&mut f, &header)?;
    Ok(header)
}

fn check_payload(f: &mut BufReader<File>, header: &Header) -> Result<(), CheckpointError> {
    let file_len = f.get_ref().metadata()?.len();
    if file_len != HEADER_LEN + header.payload_len {
        return Err(CheckpointError::Corrupt(format!(
            "{file_len} bytes, the header announces {}",
            HEADER_LEN + header.payload_len
        )));
    }
    let mut crc = crc32fast::Hasher::new();
    let mut buf = vec![0u8; 1 << 16];
    loop {
        let k = f.read(&mut buf)?;
        if k == 0 {
            break;
        }
        crc.update(&buf[..k]);
    }
    if crc.finalize() != header.crc {
        return Err(CheckpointError::Corrupt("CRC mismatch".into()));
    }
    Ok(())
}

/// Writes a checkpoint atomically: `write` streams the payload, which is checksummed on the
/// way; the header is patched with length and CRC, then the file is fsynced and renamed over
/// `path`. A crash at any point leaves the previous checkpoint intact.
pub fn save(
    path: &Path,
    scenario_hash: u64,
    write: impl FnOnce(&mut Encoder<&mut io::BufWriter<File>>) -> io::Result<()>,
) -> io::Result<u64> {
    let mut total = 0;
    crate::output::write_atomic_with(path, |w| {
        w.write_all(&MAGIC)?;
        w.write_all(&VERSION.to_le_bytes())?;
        w.write_all(&(std::mem::size_of::<Real>() as u32).to_le_bytes())?;
        w.write_all(&scenario_hash.to_le_bytes())?;
        w.write_all(&0u64.to_le_bytes())?;
        w.write_all(&0u32.to_le_bytes())?;
        let mut enc = Encoder::new(&mut *w);
        write(&mut enc)?;
        let (len, crc) = (enc.len, enc.crc.clone().finalize());
        w.seek(SeekFrom::Start(24))?;
        w.write_all(&len.to_le_bytes())?;
        w.write_all(&crc.to_le_bytes())?;
        w.seek(SeekFrom::End(0))?;
        total = HEADER_LEN + len;
        Ok(())
    })?;
    Ok(total)
}

/// Opens a checkpoint for reading: checks the header and the CRC of the whole payload (one
/// streaming pass) before `read` decodes it, so a damaged file is never applied.
pub fn load<T>(
    path: &Path,
    read: impl FnOnce(&mut Decoder<BufReader<File>>, &Header) -> Result<T, CheckpointError>,
) -> Result<T, CheckpointError> {
    let mut f = BufReader::with_capacity(1 << 16, File::open(path)?);
    let header = read_header_from(&mut f)?;
    check_payload(&mut f, &header)?;
    f.seek(SeekFrom::Start(HEADER_LEN))?;
    let mut dec = Decoder {
        r: f,
        left: header.payload_len,
    };
    let value = read(&mut dec, &header)?;
    if dec.left != 0 {
        return Err(CheckpointError::Corrupt(format!(
            "{} bytes left over after the state",
            dec.left
        )));
    }
    Ok(value)
}

/// Streams little-endian values into a writer, keeping a CRC and a byte count.
pub struct Encoder<W: Write> {
    w: W,
    crc: crc32fast::Hasher,
    len: u64,
    scratch: Vec<u8>,
}

impl<W: Write> Encoder<W> {
    pub fn new(w: W) -> Self {
        Encoder {
            w,
            crc: crc32fast::Hasher::new(),
            len: 0,
            scratch: Vec::with_capacity(1 << 16),
        }
    }

    pub fn bytes(&mut self, b: &[u8]) -> io::Result<()> {
        self.crc.update(b);
        self.len += b.len() as u64;
        self.w.write_all(b)
    }

    pub fn u8(&mut self, v: u8) -> io::Result<()> {
        self.bytes(&[v])
    }
    pub fn u32(&mut self, v: u32) -> io::Result<()> {
        self.bytes(&v.to_le_bytes())
    }
    pub fn u64(&mut self, v: u64) -> io::Result<()> {
        self.bytes(&v.to_le_bytes())
    }
    pub fn f64(&mut self, v: f64) -> io::Result<()> {
        self.bytes(&v.to_le_bytes())
    }
    pub fn bool(&mut self, v: bool) -> io::Result<()> {
        self.u8(v as u8)
    }
    /// A length-prefixed UTF-8 string.
    pub fn str(&mut self, s: &str) -> io::Result<()> {
        self.u64(s.len() as u64)?;
        self.bytes(s.as_bytes())
    }
    pub fn opt_f64(&mut self, v: Option<f64>) -> io::Result<()> {
        self.bool(v.is_some())?;
        self.f64(v.unwrap_or(0.0))
    }
    /// A length-prefixed byte array.
    pub fn byte_vec(&mut self, v: &[u8]) -> io::Result<()> {
        self.u64(v.len() as u64)?;
        self.bytes(v)
    }

    fn words<T: Copy, const N: usize>(
        &mut self,
        v: &[T],
        le: impl Fn(T) -> [u8; N],
    ) -> io::Result<()> {
        self.u64(v.len() as u64)?;
        let mut scratch = std::mem::take(&mut self.scratch);
        for chunk in v.chunks(8192) {
            scratch.clear();
            for &x in chunk {
                scratch.extend_from_slice(&le(x));
            }
            self.bytes(&scratch)?;
        }
        self.scratch = scratch;
        Ok(())
    }

    /// A length-prefixed array of `Real`s.
    pub fn reals(&mut self, v: &[Real]) -> io::Result<()> {
        self.words(v, Real::to_le_bytes)
    }
    pub fn f64s(&mut self, v: &[f64]) -> io::Result<()> {
        self.words(v, f64::to_le_bytes)
    }
    pub fn u64s(&mut self, v: &[u64]) -> io::Result<()> {
        self.words(v, u64::to_le_bytes)
    }
    pub fn u32s(&mut self, v: &[u32]) -> io::Result<()> {
        self.words(v, u32::to_le_bytes)
    }
}

/// Reads what [`Encoder`] wrote; every read is bounded by the bytes the payload has left, so a
/// damaged length cannot make it allocate without limit.
pub struct Decoder<R: Read> {
    r: R,
    left: u64,
}

impl<R: Read> Decoder<R> {
    pub fn new(r: R, len: u64) -> Self {
        Decoder { r, left: len }
    }

    pub fn bytes(&mut self, out: &mut [u8]) -> Result<(), CheckpointError> {
        if out.len() as u64 > self.left {
            return Err(CheckpointError::Corrupt("payload ends early".into()));
        }
        self.r.read_exact(out)?;
        self.left -= out.len() as u64;
        Ok(())
    }

    fn array<const N: usize>(&mut self) -> Result<[u8; N], CheckpointError> {
        let mut b = [0u8; N];
        self.bytes(&mut b)?;
        Ok(b)
    }

    pub fn u8(&mut self) -> Result<u8, CheckpointError> {
        Ok(self.array::<1>()?[0])
    }
    pub fn u32(&mut self) -> Result<u32, CheckpointError> {
        Ok(u32::from_le_bytes(self.array()?))
    }
    pub fn u64(&mut self) -> Result<u64, CheckpointError> {
        Ok(u64::from_le_bytes(self.array()?))
    }
    pub fn f64(&mut self) -> Result<f64, CheckpointError> {
        Ok(f64::from_le_bytes(self.array()?))
    }
    pub fn bool(&mut self) -> Result<bool, CheckpointError> {
        match self.u8()? {
            0 => Ok(false),
            1 => Ok(true),
            b => Err(CheckpointError::Corrupt(format!("boolean byte {b}"))),
        }
    }
    pub fn opt_f64(&mut self) -> Result<Option<f64>, CheckpointError> {
        let some = self.bool()?;
        let v = self.f64()?;
        Ok(some.then_some(v))
    }

    /// A length prefix for elements of `elem` bytes, checked against what is left.
    fn len_of(&mut self, elem: u64) -> Result<usize, CheckpointError> {
        let n = self.u64()?;
        if !matches!(n.checked_mul(elem), Some(b) if b <= self.left) {
            return Err(CheckpointError::Corrupt(format!(
                "array of {n} elements does not fit the payload"
            )));
        }
        Ok(n as usize)
    }

    pub fn str(&mut self) -> Result<String, CheckpointError> {
        let n = self.len_of(1)?;
        let mut b = vec![0u8; n];
        self.bytes(&mut b)?;
        String::from_utf8(b).map_err(|_| CheckpointError::Corrupt("string is not UTF-8".into()))
    }
    pub fn byte_vec(&mut self) -> Result<Vec<u8>, CheckpointError> {
        let n = self.len_of(1)?;
        let mut b = vec![0u8; n];
        self.bytes(&mut b)?;
        Ok(b)
    }

    fn words_into<T, const N: usize>(
        &mut self,
        out: &mut [T],
        what: &str,
        from: impl Fn([u8; N]) -> T,
    ) -> Result<(), CheckpointError> {
        let n = self.len_of(N as u64)?;
        if n != out.len() {
            return Err(CheckpointError::Mismatch(format!(
                "{what}: {n} values, this run has {}",
                out.len()
            )));
        }
        let mut buf = vec![0u8; 8192 * N];
        for chunk in out.chunks_mut(8192) {
            let b = &mut buf[..chunk.len() * N];
            self.bytes(b)?;
            for (x, w) in chunk.iter_mut().zip(b.chunks_exact(N)) {
                *x = from(w.try_into().expect("N bytes"));
            }
        }
        Ok(())
    }

    fn words_vec<T: Default + Clone, const N: usize>(
        &mut self,
        from: impl Fn([u8; N]) -> T,
    ) -> Result<Vec<T>, CheckpointError> {
        // Peek the length without consuming it twice: read it, then fill.
        let n = self.len_of(N as u64)?;
        let mut out = vec![T::default(); n];
        let mut buf = vec![0u8; 8192 * N];
        for chunk in out.chunks_mut(8192) {
            let b = &mut buf[..chunk.len() * N];
            self.bytes(b)?;
            for (x, w) in chunk.iter_mut().zip(b.chunks_exact(N)) {
                *x = from(w.try_into().expect("N bytes"));
            }
        }
        Ok(out)
    }

    /// Reads a `Real` array into `out`, whose length it must have.
    pub fn reals_into(&mut self, out: &mut [Real], what: &str) -> Result<(), CheckpointError> {
        self.words_into(out, what, Real::from_le_bytes)
    }
    pub fn reals(&mut self) -> Result<Vec<Real>, CheckpointError> {
        self.words_vec(Real::from_le_bytes)
    }
    pub fn u64s_into(&mut self, out: &mut [u64], what: &str) -> Result<(), CheckpointError> {
        self.words_into(out, what, u64::from_le_bytes)
    }
    pub fn f64s(&mut self) -> Result<Vec<f64>, CheckpointError> {
        self.words_vec(f64::from_le_bytes)
    }
    pub fn u64s(&mut self) -> Result<Vec<u64>, CheckpointError> {
        self.words_vec(u64::from_le_bytes)
    }
    pub fn u32s(&mut self) -> Result<Vec<u32>, CheckpointError> {
        self.words_vec(u32::from_le_bytes)
    }
}

/// Keys whose values differ between two resolved scenarios (TOML), as
/// `key: checkpoint A, scenario B` lines, for the message refusing a resume.
pub fn scenario_diff(checkpointed: &str, given: &str) -> Vec<String> {
    fn flatten(prefix: &str, v: &toml::Value, out: &mut Vec<(String, String)>) {
        match v {
            toml::Value::Table(t) => {
                for (k, v) in t {
                    let key = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    flatten(&key, v, out);
                }
            }
            other => out.push((prefix.to_string(), other.to_string())),
        }
    }
    let parse = |s: &str| {
        let mut out = Vec::new();
        if let Ok(v) = s.parse::<toml::Table>() {
            flatten("", &toml::Value::Table(v), &mut out);
        }
        out
    };
    let a = parse(checkpointed);
    let b = parse(given);
    let find = |v: &[(String, String)], k: &str| {
        v.iter()
            .find(|(key, _)| key == k)
            .map(|(_, x)| x.clone())
            .unwrap_or_else(|| "(not set)".into())
    };
    let mut keys: Vec<&String> = a.iter().chain(&b).map(|(k, _)| k).collect();
    keys.sort();
    keys.dedup();
    keys.into_iter()
        .filter_map(|k| {
            let (x, y) = (find(&a, k), find(&b, k));
            (x != y).then(|| format!("{k}: checkpoint {x}, scenario {y}"))
        })
        .collect()
}
