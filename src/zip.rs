//! ZIP archives: all an FMU or SSP archive needs, readable by every unzip and FMI importer.
//! Written here to keep the dependency list short. `fmu-build` writes its archives with
//! [`write`] (stored entries, no compression); the importer reads them back through
//! [`Archive`], which also reads the deflated entries other exporters write (a hull FMU of
//! one's own, docs/using-your-own-hull.md) and refuses the rest (other methods, encryption,
//! ZIP64).
//!
//! Every archive it reads is taken as hostile (docs/fmi-layer.md, "The importer's archive
//! reader"): [`Archive::parse`] checks the whole central directory and every local header
//! before a byte is inflated, and refuses
//! - an entry that would inflate to more than [`MAX_ENTRY_SIZE`], or entries that would
//!   together inflate to more than [`MAX_TOTAL_SIZE`] (by their declared sizes; inflation then
//!   stops at the first byte beyond the declared size, so it never exceeds the bounds either);
//! - a local header that disagrees with the central directory (name, method, CRC, sizes; with
//!   a data descriptor, the descriptor);
//! - entries that overlap (one deflated stream under many names: the classic zip bomb), and an
//!   end record whose entry count and directory size disagree;
//! - two names a case-insensitive file system would take for one path ([`same_path`]);
//! - a name that is not a relative path inside the archive (absolute, with `..` or a
//!   backslash, empty, with a NUL).

use std::io::Write;

const EOCD_SIGNATURE: u32 = 0x0605_4b50;
const CENTRAL_SIGNATURE: u32 = 0x0201_4b50;
const LOCAL_SIGNATURE: u32 = 0x0403_4b50;
const DESCRIPTOR_SIGNATURE: u32 = 0x0807_4b50;

/// The reflected polynomial of CRC-32 (IEEE 802.3, the ZIP one).
const CRC32_POLY: u32 = 0xEDB8_8320;

/// The tables of slicing-by-8, built once at compile time: `CRC32_TABLES[0][b]` is the CRC
/// register's update for the byte b (the classic bytewise table), `CRC32_TABLES[k][b]` the same
/// byte followed by k zero bytes, so eight bytes fold in with eight lookups at once.
const CRC32_TABLES: [[u32; 256]; 8] = {
    let mut t = [[0u32; 256]; 8];
    let mut i = 0;
    while i < 256 {
        let mut c = i as u32;
        let mut bit = 0;
        while bit < 8 {
            c = if c & 1 != 0 { CRC32_POLY ^ (c >> 1) } else { c >> 1 };
            bit += 1;
        }
        t[0][i] = c;
        i += 1;
    }
    let mut k = 1;
    while k < 8 {
        let mut i = 0;
        while i < 256 {
            let prev = t[k - 1][i];
            t[k][i] = (prev >> 8) ^ t[0][(prev & 0xFF) as usize];
            i += 1;
        }
        k += 1;
    }
    t
};

/// CRC-32 (IEEE 802.3, the ZIP one), eight bytes at a time: the importer checks every entry it
/// extracts, megabytes per FMU.
pub fn crc32(data: &[u8]) -> u32 {
    crc32_update(0xFFFF_FFFF, data) ^ 0xFFFF_FFFF
}

/// The CRC register after `data`, from `crc` (0xFFFF_FFFF at the start; the CRC is the
/// register's complement at the end): an entry's CRC over the chunks it inflates to.
fn crc32_update(mut crc: u32, data: &[u8]) -> u32 {
    let t = &CRC32_TABLES;
    let byte = |x: u32, shift: u32| ((x >> shift) & 0xFF) as usize;
    let mut blocks = data.chunks_exact(8);
    for b in &mut blocks {
        let lo = crc ^ u32::from_le_bytes([b[0], b[1], b[2], b[3]]);
        let hi = u32::from_le_bytes([b[4], b[5], b[6], b[7]]);
        crc = t[7][byte(lo, 0)] ^ t[6][byte(lo, 8)] ^ t[5][byte(lo, 16)] ^ t[4][byte(lo, 24)]
            ^ t[3][byte(hi, 0)] ^ t[2][byte(hi, 8)] ^ t[1][byte(hi, 16)] ^ t[0][byte(hi, 24)];
    }
    for &b in blocks.remainder() {
        crc = t[0][byte(crc ^ b as u32, 0)] ^ (crc >> 8);
    }
    crc
}

/// The CRC register after `n` zero bytes from `crc`, in a few steps for any `n` (zlib's
/// crc32_combine): a zero byte maps the register linearly, so that map, a 32 x 32 bit matrix,
/// is squared up to the bits of `n`.
fn crc32_zeros(mut crc: u32, mut n: u64) -> u32 {
    // Column i: the image of the register's bit i.
    fn times(m: &[u32; 32], v: u32) -> u32 {
        (0..32).filter(|i| v >> i & 1 == 1).fold(0, |r, i| r ^ m[i])
    }
    let mut op: [u32; 32] = std::array::from_fn(|i| crc32_update(1 << i, &[0]));
    while n > 0 {
        if n & 1 == 1 {
            crc = times(&op, crc);
        }
        op = std::array::from_fn(|i| times(&op, op[i]));
        n >>= 1;
    }
    crc
}

// ---------------------------------------------------------------------------------------------
// Writing

/// What the headers of an entry say of it, local and central alike. [`write`] gives each entry
/// the headers of its data; tests give them others ([`assemble`], [`finish`]), to build the
/// archives the reader must refuse.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Header {
    pub name: String,
    /// General purpose flags: bit 0 encrypted, bit 3 sizes and CRC in a data descriptor.
    pub flags: u16,
    /// 0 stored, 8 deflated.
    pub method: u16,
    pub crc32: u32,
    pub compressed_size: u32,
    pub size: u32,
}

impl Header {
    /// The headers of `data` stored under `name`.
    pub fn stored(name: &str, data: &[u8]) -> Header {
        let size = data.len() as u32;
        Header { name: name.into(), flags: 0, method: 0, crc32: crc32(data), compressed_size: size, size }
    }

    /// The headers of `data` deflated under `name`, and the deflated bytes.
    pub fn deflated(name: &str, data: &[u8]) -> (Header, Vec<u8>) {
        let mut enc = flate2::write::DeflateEncoder::new(Vec::new(), flate2::Compression::default());
        enc.write_all(data).and_then(|()| enc.flush()).expect("writing to a Vec does not fail");
        let packed = enc.finish().expect("writing to a Vec does not fail");
        let h = Header { method: 8, compressed_size: packed.len() as u32, size: data.len() as u32, ..Header::stored(name, data) };
        (h, packed)
    }

    /// The headers of `n` zero bytes deflated under `name`, and the deflated bytes: about a
    /// thousand to one, the ratio of a zip bomb. Quick for any `n`: a mebibyte is deflated once,
    /// ended by a full flush (byte-aligned, referring to nothing before it), and repeated.
    pub fn zeros(name: &str, n: u64) -> (Header, Vec<u8>) {
        const UNIT: u64 = 1 << 20;
        let zero = vec![0u8; UNIT as usize];
        let deflate = |len: u64, flush: flate2::FlushCompress| {
            let mut c = flate2::Compress::new(flate2::Compression::best(), false);
            let mut out = Vec::with_capacity(4096);
            let input = &zero[..len as usize];
            // Done when the input is in and the flush left room to spare.
            loop {
                out.reserve(4096);
                let at = c.total_in() as usize;
                c.compress_vec(&input[at..], &mut out, flush).expect("deflating to a Vec does not fail");
                if c.total_in() == len && out.len() < out.capacity() {
                    return out;
                }
            }
        };
        let unit = deflate(UNIT, flate2::FlushCompress::Full);
        let mut packed = unit.repeat((n / UNIT) as usize);
        packed.extend(deflate(n % UNIT, flate2::FlushCompress::Finish));
        let crc = crc32_zeros(0xFFFF_FFFF, n) ^ 0xFFFF_FFFF;
        let h = Header { name: name.into(), flags: 0, method: 8, crc32: crc, compressed_size: packed.len() as u32, size: n as u32 };
        (h, packed)
    }

    /// The local header (its data follows it).
    pub fn local(&self) -> Vec<u8> {
        self.bytes(None)
    }

    /// The local header, or with `central_offset` the central one of an entry whose local
    /// header is at that offset.
    fn bytes(&self, central_offset: Option<u32>) -> Vec<u8> {
        // 1980-01-01 00:00: a fixed date keeps the archive reproducible.
        let (time, date) = (0u16, (0u16 << 9) | (1 << 5) | 1);
        let mut h = Vec::new();
        h.extend_from_slice(&if central_offset.is_some() { CENTRAL_SIGNATURE } else { LOCAL_SIGNATURE }.to_le_bytes());
        if central_offset.is_some() {
            h.extend_from_slice(&20u16.to_le_bytes()); // version made by
        }
        h.extend_from_slice(&20u16.to_le_bytes()); // version needed
        h.extend_from_slice(&self.flags.to_le_bytes());
        h.extend_from_slice(&self.method.to_le_bytes());
        h.extend_from_slice(&time.to_le_bytes());
        h.extend_from_slice(&date.to_le_bytes());
        h.extend_from_slice(&self.crc32.to_le_bytes());
        h.extend_from_slice(&self.compressed_size.to_le_bytes());
        h.extend_from_slice(&self.size.to_le_bytes());
        h.extend_from_slice(&(self.name.len() as u16).to_le_bytes());
        h.extend_from_slice(&0u16.to_le_bytes()); // extra length
        if let Some(offset) = central_offset {
            h.extend_from_slice(&0u16.to_le_bytes()); // comment length
            h.extend_from_slice(&0u16.to_le_bytes()); // disk
            h.extend_from_slice(&0u16.to_le_bytes()); // internal attributes
            h.extend_from_slice(&((0o100644u32) << 16).to_le_bytes()); // external: rw-r--r--
            h.extend_from_slice(&offset.to_le_bytes());
        }
        h.extend_from_slice(self.name.as_bytes());
        h
    }
}

/// Writes `files` (path inside the archive, content) as a ZIP archive of stored entries.
pub fn write(files: &[(String, Vec<u8>)]) -> Vec<u8> {
    let entries: Vec<(Header, &[u8])> = files.iter().map(|(name, data)| (Header::stored(name, data), &data[..])).collect();
    assemble(&entries)
}

/// An archive of `entries`, each its headers (as given) and its data (as it is in the archive),
/// one after the other.
pub fn assemble(entries: &[(Header, &[u8])]) -> Vec<u8> {
    let mut out = Vec::new();
    let mut central = Vec::new();
    for (h, data) in entries {
        central.push((h.clone(), out.len() as u32));
        out.extend(h.local());
        out.extend_from_slice(data);
    }
    finish(out, &central)
}

/// `body` (the local headers and their data) followed by the central directory of `central`
/// (each entry's headers and the offset of its local header) and the end record.
pub fn finish(mut out: Vec<u8>, central: &[(Header, u32)]) -> Vec<u8> {
    let central_offset = out.len() as u32;
    for (h, offset) in central {
        out.extend(h.bytes(Some(*offset)));
    }
    let central_size = out.len() as u32 - central_offset;
    out.extend_from_slice(&EOCD_SIGNATURE.to_le_bytes());
    out.extend_from_slice(&0u16.to_le_bytes());
    out.extend_from_slice(&0u16.to_le_bytes());
    out.extend_from_slice(&(central.len() as u16).to_le_bytes());
    out.extend_from_slice(&(central.len() as u16).to_le_bytes());
    out.extend_from_slice(&central_size.to_le_bytes());
    out.extend_from_slice(&central_offset.to_le_bytes());
    out.extend_from_slice(&0u16.to_le_bytes());
    out
}

// ---------------------------------------------------------------------------------------------
// Reading (read.rs)

mod read;

pub use read::{clean_path, same_path, Archive, CopyError, Entry, MAX_ENTRY_SIZE, MAX_TOTAL_SIZE};

#[cfg(test)]
mod tests;
