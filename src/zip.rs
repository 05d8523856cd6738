//! ZIP archives: all an FMU or SSP archive needs, readable by every unzip and FMI importer.
//! Written here to keep the dependency list short. `fmu-build` writes its archives with
//! [`write`] (stored entries, no compression); the importer reads them back with
//! [`central_directory`] and [`entry_data`], which also read the deflated entries other
//! exporters write (a hull FMU of one's own, docs/using-your-own-hull.md) and refuse the rest
//! (other methods, encryption, ZIP64).

use std::borrow::Cow;
use std::io::Read;

const EOCD_SIGNATURE: u32 = 0x0605_4b50;
const CENTRAL_SIGNATURE: u32 = 0x0201_4b50;
const LOCAL_SIGNATURE: u32 = 0x0403_4b50;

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
    let t = &CRC32_TABLES;
    let byte = |x: u32, shift: u32| ((x >> shift) & 0xFF) as usize;
    let mut crc = 0xFFFF_FFFFu32;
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
    crc ^ 0xFFFF_FFFF
}

// ---------------------------------------------------------------------------------------------
// Writing

/// Writes `files` (path inside the archive, content) as a ZIP archive.
pub fn write(files: &[(String, Vec<u8>)]) -> Vec<u8> {
    let mut out = Vec::new();
    let mut central = Vec::new();
    // 1980-01-01 00:00: a fixed date keeps the archive reproducible.
    let (time, date) = (0u16, (0u16 << 9) | (1 << 5) | 1);
    for (name, data) in files {
        let offset = out.len() as u32;
        let crc = crc32(data);
        let size = data.len() as u32;
        let header = |sig: u32, central: bool| {
            let mut h = Vec::new();
            h.extend_from_slice(&sig.to_le_bytes());
            if central {
                h.extend_from_slice(&20u16.to_le_bytes()); // version made by
            }
            h.extend_from_slice(&20u16.to_le_bytes()); // version needed
            h.extend_from_slice(&0u16.to_le_bytes()); // flags
            h.extend_from_slice(&0u16.to_le_bytes()); // method: stored
            h.extend_from_slice(&time.to_le_bytes());
            h.extend_from_slice(&date.to_le_bytes());
            h.extend_from_slice(&crc.to_le_bytes());
            h.extend_from_slice(&size.to_le_bytes());
            h.extend_from_slice(&size.to_le_bytes());
            h.extend_from_slice(&(name.len() as u16).to_le_bytes());
            h.extend_from_slice(&0u16.to_le_bytes()); // extra length
            if central {
                h.extend_from_slice(&0u16.to_le_bytes()); // comment length
                h.extend_from_slice(&0u16.to_le_bytes()); // disk
                h.extend_from_slice(&0u16.to_le_bytes()); // internal attributes
                h.extend_from_slice(&((0o100644u32) << 16).to_le_bytes()); // external: rw-r--r--
                h.extend_from_slice(&offset.to_le_bytes());
            }
            h.extend_from_slice(name.as_bytes());
            h
        };
        out.extend(header(LOCAL_SIGNATURE, false));
        out.extend_from_slice(data);
        central.extend(header(CENTRAL_SIGNATURE, true));
    }
    let central_offset = out.len() as u32;
    let central_size = central.len() as u32;
    out.extend(central);
    out.extend_from_slice(&EOCD_SIGNATURE.to_le_bytes());
    out.extend_from_slice(&0u16.to_le_bytes());
    out.extend_from_slice(&0u16.to_le_bytes());
    out.extend_from_slice(&(files.len() as u16).to_le_bytes());
    out.extend_from_slice(&(files.len() as u16).to_le_bytes());
    out.extend_from_slice(&central_size.to_le_bytes());
    out.extend_from_slice(&central_offset.to_le_bytes());
    out.extend_from_slice(&0u16.to_le_bytes());
    out
}

// ---------------------------------------------------------------------------------------------
// Reading

/// One entry of the central directory.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Entry {
    /// The path inside the archive, as written (a directory's ends with `/`).
    pub name: String,
    method: u16,
    flags: u16,
    crc32: u32,
    compressed_size: u32,
    size: u32,
    local_header_offset: u32,
}

fn u16_at(b: &[u8], at: usize) -> Result<u16, String> {
    b.get(at..at + 2).map(|s| u16::from_le_bytes([s[0], s[1]])).ok_or_else(|| format!("truncated at byte {at}"))
}

fn u32_at(b: &[u8], at: usize) -> Result<u32, String> {
    b.get(at..at + 4).map(|s| u32::from_le_bytes([s[0], s[1], s[2], s[3]])).ok_or_else(|| format!("truncated at byte {at}"))
}

/// The central directory, found through the end-of-central-directory record.
pub fn central_directory(zip: &[u8]) -> Result<Vec<Entry>, String> {
    const EOCD_LEN: usize = 22;
    if zip.len() < EOCD_LEN {
        return Err(format!("{} bytes: too short for a ZIP archive", zip.len()));
    }
    // The record is the last 22 bytes plus a comment of up to 65535 bytes.
    let lowest = zip.len().saturating_sub(EOCD_LEN + 0xFFFF);
    let eocd = (lowest..=zip.len() - EOCD_LEN)
        .rev()
        .find(|&at| u32_at(zip, at) == Ok(EOCD_SIGNATURE))
        .ok_or("no end-of-central-directory record: not a ZIP archive")?;
    let count = u16_at(zip, eocd + 10)?;
    let offset = u32_at(zip, eocd + 16)?;
    if count == 0xFFFF || offset == 0xFFFF_FFFF {
        return Err("a ZIP64 archive; this loader reads plain ZIP archives, as fmu-build writes them".into());
    }
    let mut at = offset as usize;
    let mut entries = Vec::with_capacity(count as usize);
    for i in 0..count {
        if u32_at(zip, at)? != CENTRAL_SIGNATURE {
            return Err(format!("central directory entry {i} at byte {at}: bad signature"));
        }
        let name_len = u16_at(zip, at + 28)? as usize;
        let extra_len = u16_at(zip, at + 30)? as usize;
        let comment_len = u16_at(zip, at + 32)? as usize;
        let name = zip.get(at + 46..at + 46 + name_len).ok_or_else(|| format!("central directory entry {i}: truncated name"))?;
        let name = String::from_utf8(name.to_vec()).map_err(|_| format!("central directory entry {i}: the name is not UTF-8"))?;
        entries.push(Entry {
            name,
            flags: u16_at(zip, at + 8)?,
            method: u16_at(zip, at + 10)?,
            crc32: u32_at(zip, at + 16)?,
            compressed_size: u32_at(zip, at + 20)?,
            size: u32_at(zip, at + 24)?,
            local_header_offset: u32_at(zip, at + 42)?,
        });
        at += 46 + name_len + extra_len + comment_len;
    }
    Ok(entries)
}

/// The content of an entry, stored or deflated, its CRC checked.
pub fn entry_data<'a>(zip: &'a [u8], e: &Entry) -> Result<Cow<'a, [u8]>, String> {
    if e.method != 0 && e.method != 8 {
        return Err(format!("entry {} uses compression method {}; this loader reads stored and deflated entries", e.name, e.method));
    }
    if e.flags & 1 != 0 {
        return Err(format!("entry {} is encrypted", e.name));
    }
    if e.method == 0 && e.compressed_size != e.size {
        return Err(format!("entry {} is stored but its sizes differ ({} and {})", e.name, e.compressed_size, e.size));
    }
    let at = e.local_header_offset as usize;
    if u32_at(zip, at)? != LOCAL_SIGNATURE {
        return Err(format!("entry {}: no local header at byte {at}", e.name));
    }
    let start = at + 30 + u16_at(zip, at + 26)? as usize + u16_at(zip, at + 28)? as usize;
    let raw = zip
        .get(start..start.saturating_add(e.compressed_size as usize))
        .ok_or_else(|| format!("entry {}: the archive ends inside its data", e.name))?;
    let data = if e.method == 0 {
        Cow::Borrowed(raw)
    } else {
        // The size from the central directory bounds what the stream may expand to.
        let mut out = Vec::with_capacity(e.size as usize);
        flate2::read::DeflateDecoder::new(raw)
            .take(e.size as u64 + 1)
            .read_to_end(&mut out)
            .map_err(|err| format!("entry {}: not a valid deflate stream ({err})", e.name))?;
        if out.len() != e.size as usize {
            return Err(format!("entry {}: inflates to {} bytes, the archive says {}", e.name, out.len(), e.size));
        }
        Cow::Owned(out)
    };
    let crc = crc32(&data);
    if crc != e.crc32 {
        return Err(format!("entry {}: CRC mismatch (the archive says {:08x}, the data has {crc:08x})", e.name, e.crc32));
    }
    Ok(data)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn archive(files: &[(&str, &[u8])]) -> Vec<u8> {
        write(&files.iter().map(|(name, data)| (name.to_string(), data.to_vec())).collect::<Vec<_>>())
    }

    /// A one-entry archive of `write` with the method in both headers replaced, and the data
    /// changed after its CRC was taken if `corrupt`.
    fn broken(name: &str, data: &[u8], method: u16, corrupt: bool) -> Vec<u8> {
        let mut a = archive(&[(name, data)]);
        // One entry: the local header at 0, its data after 30 + name bytes, then the central one.
        let (local, data_at) = (0, 30 + name.len());
        let central = data_at + data.len();
        a[local + 8..local + 10].copy_from_slice(&method.to_le_bytes());
        a[central + 10..central + 12].copy_from_slice(&method.to_le_bytes());
        if corrupt {
            a[data_at] ^= 1;
        }
        a
    }

    #[test]
    fn crc32_of_known_string() {
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
    }

    /// The bytewise CRC-32 this module shipped before (its table rebuilt on every call): what
    /// the sliced version must reproduce.
    fn crc32_bytewise(data: &[u8]) -> u32 {
        let mut table = [0u32; 256];
        for (i, entry) in table.iter_mut().enumerate() {
            let mut c = i as u32;
            for _ in 0..8 {
                c = if c & 1 != 0 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 };
            }
            *entry = c;
        }
        let mut crc = 0xFFFF_FFFFu32;
        for &b in data {
            crc = table[((crc ^ b as u32) & 0xFF) as usize] ^ (crc >> 8);
        }
        crc ^ 0xFFFF_FFFF
    }

    #[test]
    fn crc32_eight_bytes_at_a_time_is_the_bytewise_crc() {
        // A megabyte of xorshift noise, longer than any entry of an FMU of ours; every length
        // up to 64 and every start within a block, so the tail and unaligned starts are covered.
        let mut x = 0x9E37_79B9_7F4A_7C15u64;
        let data: Vec<u8> = (0..1 << 20)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                (x >> 32) as u8
            })
            .collect();
        assert_eq!(crc32(&data), crc32_bytewise(&data));
        for start in 0..8 {
            for len in 0..64 {
                let s = &data[start..start + len];
                assert_eq!(crc32(s), crc32_bytewise(s), "start {start}, length {len}");
            }
        }
        assert_eq!(crc32(&[]), 0);
    }

    #[test]
    fn reads_back_what_it_writes() {
        let a = archive(&[("modelDescription.xml", b"<x/>"), ("binaries/linux64/M.so", b"\x7fELF..."), ("empty", b"")]);
        let entries = central_directory(&a).expect("a valid archive");
        assert_eq!(entries.iter().map(|e| e.name.as_str()).collect::<Vec<_>>(), ["modelDescription.xml", "binaries/linux64/M.so", "empty"]);
        assert_eq!(entry_data(&a, &entries[0]).as_deref(), Ok(&b"<x/>"[..]));
        assert_eq!(entry_data(&a, &entries[1]).as_deref(), Ok(&b"\x7fELF..."[..]));
        assert_eq!(entry_data(&a, &entries[2]).as_deref(), Ok(&b""[..]));
        assert_eq!(archive(&[("a", b"1")]), archive(&[("a", b"1")]), "no time stamp: the same files give the same archive");
    }

    /// A one-entry archive whose entry is `data` deflated (as zipfile, PythonFMU and most FMU
    /// exporters write them): `write`'s archive of the compressed bytes, its headers patched.
    fn deflated(name: &str, data: &[u8]) -> Vec<u8> {
        use std::io::Write;
        let mut enc = flate2::write::DeflateEncoder::new(Vec::new(), flate2::Compression::default());
        enc.write_all(data).unwrap();
        let packed = enc.finish().unwrap();
        let mut a = archive(&[(name, &packed)]);
        let central = 30 + name.len() + packed.len();
        for (header, method_at) in [(0, 8), (central, 10)] {
            let at = header + method_at;
            a[at..at + 2].copy_from_slice(&8u16.to_le_bytes());
            a[at + 6..at + 10].copy_from_slice(&crc32(data).to_le_bytes());
            a[at + 14..at + 18].copy_from_slice(&(data.len() as u32).to_le_bytes());
        }
        a
    }

    #[test]
    fn reads_deflated_entries_and_checks_them() {
        let text = b"<fmiModelDescription/> ".repeat(50);
        let a = deflated("modelDescription.xml", &text);
        let e = central_directory(&a).unwrap().remove(0);
        assert!(a.len() < text.len(), "the entry is compressed");
        assert_eq!(entry_data(&a, &e).as_deref(), Ok(&text[..]));
        // A stream that ends early, or expands to more than the archive says, is refused.
        let mut short = a.clone();
        // The central header (46 bytes and the name) sits before the 22-byte end record; its
        // uncompressed size is at byte 24.
        let size_at = a.len() - 22 - (46 + e.name.len()) + 24;
        short[size_at..size_at + 4].copy_from_slice(&(text.len() as u32 + 5).to_le_bytes());
        assert!(entry_data(&short, &central_directory(&short).unwrap()[0]).is_err_and(|m| m.contains("inflates to")));
        let mut long = a.clone();
        long[size_at..size_at + 4].copy_from_slice(&(text.len() as u32 - 5).to_le_bytes());
        assert!(entry_data(&long, &central_directory(&long).unwrap()[0]).is_err_and(|m| m.contains("inflates to")));
    }

    #[test]
    fn refuses_bad_deflate_crc_mismatch_and_garbage() {
        let first = |a: &[u8]| central_directory(a).expect("the directory itself is fine").remove(0);
        let not_deflate = broken("a.txt", b"hello", 8, false);
        assert!(entry_data(&not_deflate, &first(&not_deflate)).is_err(), "stored bytes are no deflate stream of that size");
        let corrupt = broken("b.txt", b"hello", 0, true);
        assert!(entry_data(&corrupt, &first(&corrupt)).is_err_and(|m| m.contains("b.txt: CRC mismatch")));
        let other = broken("c.txt", b"hello", 12, false);
        assert!(entry_data(&other, &first(&other)).is_err_and(|m| m.contains("compression method 12")));
        assert!(central_directory(b"PK\x03\x04 certainly not a whole archive").is_err());
        assert!(central_directory(&[]).is_err());
        // Cut anywhere: an error, never a panic.
        let good = archive(&[("a.txt", b"hello")]);
        for n in 0..good.len() {
            assert!(central_directory(&good[..n]).is_err(), "cut at {n}");
        }
        // A central directory pointing past the end.
        let mut bad = good.clone();
        let at = bad.len() - 6;
        bad[at..at + 4].copy_from_slice(&0x7fff_0000u32.to_le_bytes());
        assert!(central_directory(&bad).is_err());
    }
}
