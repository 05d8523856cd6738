//! Reading: [`Archive::parse`] checks an archive whole, [`Archive::copy_to`] inflates an entry
//! within its declared size (the module documentation of [`crate::zip`]).

use std::borrow::Cow;
use std::collections::HashMap;
use std::io::{Read, Write};

use super::{crc32, crc32_update, Header, CENTRAL_SIGNATURE, DESCRIPTOR_SIGNATURE, EOCD_SIGNATURE, LOCAL_SIGNATURE};

/// The most one entry may inflate to: 128 MiB. This project's largest entry, a Linux binary,
/// is 0.73 MB; a third-party FMU's binaries are tens of MB, one entry each. An entry whose
/// headers declare more is refused before anything is inflated.
pub const MAX_ENTRY_SIZE: u64 = 128 << 20;

/// The most all the entries of an archive may inflate to together: 512 MiB (an FMU of this
/// project: 1.5 MB at most; a third-party one with binaries for several platforms: tens of MB
/// to a few hundred). Also the largest archive file the importer reads: its entries could not
/// be within the bound otherwise (to the few bytes of headers).
pub const MAX_TOTAL_SIZE: u64 = 512 << 20;

/// One entry of a checked archive ([`Archive::entries`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Entry {
    /// The path inside the archive, as written (a directory's ends with `/`).
    pub name: String,
    /// The same as a relative path ([`clean_path`]): where an extraction puts it.
    pub path: String,
    method: u16,
    crc32: u32,
    compressed_size: u32,
    size: u32,
    /// Where its data starts, after the local header.
    data_start: usize,
}

impl Entry {
    /// What it inflates to, in bytes (its headers say so, and [`Archive::copy_to`] holds it to it).
    pub fn size(&self) -> u64 {
        self.size as u64
    }

    pub fn is_dir(&self) -> bool {
        self.name.ends_with('/')
    }
}

/// Why copying an entry failed.
#[derive(Debug)]
pub enum CopyError {
    /// The entry is not what its headers say (a message naming it).
    Archive(String),
    /// The writer failed.
    Write(std::io::Error),
}

/// A ZIP archive whose central directory and local headers have been checked ([`Archive::parse`]).
pub struct Archive<'a> {
    zip: &'a [u8],
    entries: Vec<Entry>,
}

fn u16_at(b: &[u8], at: usize) -> Result<u16, String> {
    b.get(at..at.saturating_add(2)).map(|s| u16::from_le_bytes([s[0], s[1]])).ok_or_else(|| format!("truncated at byte {at}"))
}

fn u32_at(b: &[u8], at: usize) -> Result<u32, String> {
    b.get(at..at.saturating_add(4)).map(|s| u32::from_le_bytes([s[0], s[1], s[2], s[3]])).ok_or_else(|| format!("truncated at byte {at}"))
}

/// Refuses a name that is not a relative path inside the archive: empty, absolute, with a `..`
/// component, a backslash (a separator to Windows tools, not to ZIP) or a NUL.
fn relative_path(name: &str) -> Result<(), String> {
    if name.is_empty() || name.starts_with('/') || name.contains(['\\', '\0']) || name.split('/').any(|c| c == "..") {
        return Err(format!("entry {name:?}: not a relative path inside the archive"));
    }
    Ok(())
}

/// The path an extraction makes of `name`: its components without empty and `.` ones.
pub fn clean_path(name: &str) -> String {
    name.split('/').filter(|c| !c.is_empty() && *c != ".").collect::<Vec<_>>().join("/")
}

/// The path a case-insensitive file system (Windows', macOS's by default) makes of `name`: its
/// [`clean_path`] in lower case. Two entries of the same path are one file to a tool that
/// extracts there, the first or the last of them depending on the tool; [`Archive::parse`]
/// refuses them, as it refuses a file that another entry takes for a folder.
pub fn same_path(name: &str) -> String {
    clean_path(name).to_lowercase()
}

/// An entry as the central directory has it, and its bytes in the archive (local header, data,
/// data descriptor).
struct Located {
    entry: Entry,
    span: std::ops::Range<usize>,
    central: Header,
    local: Header,
    /// The data descriptor's CRC and sizes, if the entry has one.
    descriptor: Option<(u32, u32, u32)>,
}

impl<'a> Archive<'a> {
    /// Reads and checks the central directory and every local header (see the module's
    /// documentation); inflates nothing. An error names the entry and, for a bound, the bound.
    pub fn parse(zip: &'a [u8]) -> Result<Archive<'a>, String> {
        const EOCD_LEN: usize = 22;
        if zip.len() < EOCD_LEN {
            return Err(format!("{} bytes: too short for a ZIP archive", zip.len()));
        }
        // The record is the last 22 bytes plus a comment of up to 65535 bytes, which must end
        // the file.
        let lowest = zip.len().saturating_sub(EOCD_LEN + 0xFFFF);
        let eocd = (lowest..=zip.len() - EOCD_LEN)
            .rev()
            .find(|&at| u32_at(zip, at) == Ok(EOCD_SIGNATURE) && u16_at(zip, at + 20).is_ok_and(|c| at + EOCD_LEN + c as usize == zip.len()))
            .ok_or("no end-of-central-directory record: not a ZIP archive")?;
        let (disk, central_disk) = (u16_at(zip, eocd + 4)?, u16_at(zip, eocd + 6)?);
        let (on_disk, count) = (u16_at(zip, eocd + 8)?, u16_at(zip, eocd + 10)?);
        let offset = u32_at(zip, eocd + 16)?;
        if count == 0xFFFF || offset == 0xFFFF_FFFF {
            return Err("a ZIP64 archive; this loader reads plain ZIP archives, as fmu-build writes them".into());
        }
        if disk != 0 || central_disk != 0 || on_disk != count {
            return Err("an archive split over several disks".into());
        }
        let central_start = offset as usize;
        let mut at = central_start;
        let mut located = Vec::with_capacity(count as usize);
        for i in 0..count {
            if u32_at(zip, at)? != CENTRAL_SIGNATURE {
                return Err(format!("central directory entry {i} at byte {at}: bad signature"));
            }
            let name_len = u16_at(zip, at + 28)? as usize;
            let extra_len = u16_at(zip, at + 30)? as usize;
            let comment_len = u16_at(zip, at + 32)? as usize;
            let name = zip.get(at + 46..at + 46 + name_len).ok_or_else(|| format!("central directory entry {i}: truncated name"))?;
            let name = String::from_utf8(name.to_vec()).map_err(|_| format!("central directory entry {i}: the name is not UTF-8"))?;
            let header = Header {
                name,
                flags: u16_at(zip, at + 8)?,
                method: u16_at(zip, at + 10)?,
                crc32: u32_at(zip, at + 16)?,
                compressed_size: u32_at(zip, at + 20)?,
                size: u32_at(zip, at + 24)?,
            };
            located.push(locate(zip, header, u32_at(zip, at + 42)? as usize)?);
            at += 46 + name_len + extra_len + comment_len;
        }
        // Readers that walk the directory by its size and readers that count its entries must
        // see the same entries.
        let central_size = u32_at(zip, eocd + 12)? as usize;
        if at - central_start != central_size {
            return Err(format!(
                "the end record gives the central directory {central_size} bytes, its {count} entries take {}",
                at - central_start
            ));
        }
        if at > eocd {
            return Err("the central directory runs into its end record".into());
        }
        check_layout(&located, central_start)?;
        located.iter().try_for_each(agree)?;
        check_names(&located)?;
        let mut total = 0u64;
        for l in &located {
            total += l.entry.size();
            if total > MAX_TOTAL_SIZE {
                return Err(format!(
                    "entry {}: the entries up to it inflate to {total} bytes, above the bound of {MAX_TOTAL_SIZE} bytes per archive (zip::MAX_TOTAL_SIZE)",
                    l.entry.name
                ));
            }
        }
        Ok(Archive { zip, entries: located.into_iter().map(|l| l.entry).collect() })
    }

    /// The entries, in the central directory's order.
    pub fn entries(&self) -> &[Entry] {
        &self.entries
    }

    /// The entry of that path ([`clean_path`]: `./a//b` is `a/b`; the case counts).
    pub fn find(&self, path: &str) -> Option<&Entry> {
        let path = clean_path(path);
        self.entries.iter().find(|e| e.path == path)
    }

    /// The content of an entry, its size and CRC checked.
    pub fn read(&self, e: &Entry) -> Result<Cow<'a, [u8]>, String> {
        let raw = self.raw(e)?;
        if e.method == 0 {
            self.check(e, raw.len() as u64, crc32(raw))?;
            return Ok(Cow::Borrowed(raw));
        }
        let mut out = Vec::with_capacity(e.size as usize);
        self.copy_to(e, &mut out).map_err(|err| match err {
            CopyError::Archive(m) => m,
            CopyError::Write(w) => format!("entry {}: {w}", e.name),
        })?;
        Ok(Cow::Owned(out))
    }

    /// Writes the content of an entry to `out` as it inflates, in chunks. Inflation stops at the
    /// first byte beyond the size the headers declare; the size and the CRC are checked at the
    /// end (a caller that keeps what it wrote should wait for `Ok`).
    pub fn copy_to<W: Write>(&self, e: &Entry, out: &mut W) -> Result<(), CopyError> {
        let raw = self.raw(e).map_err(CopyError::Archive)?;
        let (mut n, mut crc) = (0u64, 0xFFFF_FFFFu32);
        if e.method == 0 {
            (n, crc) = (raw.len() as u64, crc32_update(crc, raw));
            out.write_all(raw).map_err(CopyError::Write)?;
        } else {
            let mut inflater = flate2::read::DeflateDecoder::new(raw);
            let mut buf = vec![0u8; 64 << 10];
            loop {
                // One byte more than the rest of the declared size at most: enough to tell a
                // stream that goes on.
                let want = (e.size() - n + 1).min(buf.len() as u64) as usize;
                let k = inflater
                    .read(&mut buf[..want])
                    .map_err(|err| CopyError::Archive(format!("entry {}: not a valid deflate stream ({err})", e.name)))?;
                if k == 0 {
                    break;
                }
                n += k as u64;
                if n > e.size() {
                    return Err(CopyError::Archive(format!(
                        "entry {}: inflates to more than the {} bytes its headers declare (stopped there)",
                        e.name, e.size
                    )));
                }
                crc = crc32_update(crc, &buf[..k]);
                out.write_all(&buf[..k]).map_err(CopyError::Write)?;
            }
            if inflater.total_in() != raw.len() as u64 {
                return Err(CopyError::Archive(format!(
                    "entry {}: its deflate stream ends after {} of the {} bytes its headers declare",
                    e.name,
                    inflater.total_in(),
                    raw.len()
                )));
            }
        }
        self.check(e, n, crc ^ 0xFFFF_FFFF).map_err(CopyError::Archive)
    }

    /// The entry's data as it is in the archive (stored or deflated).
    fn raw(&self, e: &Entry) -> Result<&'a [u8], String> {
        if e.method != 0 && e.method != 8 {
            return Err(format!("entry {} uses compression method {}; this loader reads stored and deflated entries", e.name, e.method));
        }
        self.zip
            .get(e.data_start..e.data_start.saturating_add(e.compressed_size as usize))
            .ok_or_else(|| format!("entry {}: the archive ends inside its data", e.name))
    }

    fn check(&self, e: &Entry, size: u64, crc: u32) -> Result<(), String> {
        if size != e.size() {
            return Err(format!("entry {}: inflates to {size} bytes, its headers declare {}", e.name, e.size));
        }
        if crc != e.crc32 {
            return Err(format!("entry {}: CRC mismatch (the archive says {:08x}, the data has {crc:08x})", e.name, e.crc32));
        }
        Ok(())
    }
}

/// Checks an entry of the central directory against the bounds, reads its local header (and
/// data descriptor) and finds its bytes; [`agree`] compares them.
fn locate(zip: &[u8], c: Header, local: usize) -> Result<Located, String> {
    let name = &c.name;
    if c.method != 0 && c.method != 8 {
        return Err(format!("entry {name} uses compression method {}; this loader reads stored and deflated entries", c.method));
    }
    if c.flags & 1 != 0 {
        return Err(format!("entry {name} is encrypted"));
    }
    if c.method == 0 && c.compressed_size != c.size {
        return Err(format!("entry {name} is stored but its sizes differ ({} and {})", c.compressed_size, c.size));
    }
    if c.size as u64 > MAX_ENTRY_SIZE {
        return Err(format!("entry {name}: inflates to {} bytes, above the bound of {MAX_ENTRY_SIZE} bytes per entry (zip::MAX_ENTRY_SIZE)", c.size));
    }
    relative_path(name)?;
    if u32_at(zip, local)? != LOCAL_SIGNATURE {
        return Err(format!("entry {name}: no local header at byte {local}"));
    }
    let name_len = u16_at(zip, local + 26)? as usize;
    let data_start = local + 30 + name_len + u16_at(zip, local + 28)? as usize;
    let l = Header {
        name: String::from_utf8_lossy(zip.get(local + 30..local + 30 + name_len).ok_or_else(|| format!("entry {name}: truncated local header"))?)
            .into_owned(),
        flags: u16_at(zip, local + 6)?,
        method: u16_at(zip, local + 8)?,
        crc32: u32_at(zip, local + 14)?,
        compressed_size: u32_at(zip, local + 18)?,
        size: u32_at(zip, local + 22)?,
    };
    let data_end = data_start
        .checked_add(c.compressed_size as usize)
        .filter(|&end| end <= zip.len())
        .ok_or_else(|| format!("entry {name}: the archive ends inside its data"))?;
    // With flag 3, the CRC and the sizes follow the data, after a signature or not.
    let (descriptor, end) = if l.flags & 8 == 0 {
        (None, data_end)
    } else {
        let skip = if u32_at(zip, data_end) == Ok(DESCRIPTOR_SIGNATURE) { 4 } else { 0 };
        let at = data_end + skip;
        let values = (u32_at(zip, at)?, u32_at(zip, at + 4)?, u32_at(zip, at + 8)?);
        (Some(values), at + 12)
    };
    let entry = Entry { name: c.name.clone(), path: clean_path(&c.name), method: c.method, crc32: c.crc32, compressed_size: c.compressed_size, size: c.size, data_start };
    Ok(Located { entry, span: local..end, central: c, local: l, descriptor })
}

/// Refuses an entry whose local header (or data descriptor) disagrees with the central
/// directory: another name, method, CRC or size than the one the reader goes by.
fn agree(l: &Located) -> Result<(), String> {
    let (c, name) = (&l.central, &l.central.name);
    let disagree = |what: String| format!("entry {name}: its local header and the central directory disagree on {what}");
    if l.local.name != c.name {
        return Err(disagree(format!("the name ({:?} and {:?})", l.local.name, c.name)));
    }
    if l.local.method != c.method || l.local.flags & 1 != 0 {
        return Err(disagree("the method or encryption".into()));
    }
    let sizes = |h: &Header| (h.crc32, h.compressed_size, h.size);
    let described = |(crc, compressed, size): (u32, u32, u32)| format!("CRC {crc:08x}, {compressed} bytes compressed, {size} inflated");
    match l.descriptor {
        // The local header has zeros there, or the same values.
        Some(_) if sizes(&l.local) != (0, 0, 0) && sizes(&l.local) != sizes(c) => {
            Err(disagree(format!("the CRC or the sizes (local: {}; central: {})", described(sizes(&l.local)), described(sizes(c)))))
        }
        Some(d) if d != sizes(c) => Err(format!(
            "entry {name}: its data descriptor and the central directory disagree on the CRC or the sizes (descriptor: {}; central: {})",
            described(d),
            described(sizes(c))
        )),
        None if sizes(&l.local) != sizes(c) => {
            Err(disagree(format!("the CRC or the sizes (local: {}; central: {})", described(sizes(&l.local)), described(sizes(c)))))
        }
        _ => Ok(()),
    }
}

/// Refuses entries whose bytes overlap (the same data under two names), or run into the
/// central directory; sorts them by position to tell.
fn check_layout(located: &[Located], central_start: usize) -> Result<(), String> {
    let mut by_start: Vec<&Located> = located.iter().collect();
    by_start.sort_by_key(|l| l.span.start);
    for pair in by_start.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        if b.span.start < a.span.end {
            return Err(format!(
                "entries {} (bytes {}..{}) and {} (bytes {}..{}) overlap: one entry's data under two names",
                a.entry.name, a.span.start, a.span.end, b.entry.name, b.span.start, b.span.end
            ));
        }
    }
    match by_start.last() {
        Some(l) if l.span.end > central_start => Err(format!("entry {}: its data runs into the central directory", l.entry.name)),
        _ => Ok(()),
    }
}

/// Refuses two entries of the same path ([`same_path`]), and a file that another entry takes
/// for a folder.
fn check_names(located: &[Located]) -> Result<(), String> {
    let mut seen: HashMap<String, &Entry> = HashMap::with_capacity(located.len());
    for l in located {
        if let Some(first) = seen.insert(same_path(&l.entry.name), &l.entry) {
            return Err(format!(
                "entries {:?} and {:?} are the same path (compared without case, as Windows and macOS extract them): a duplicate name",
                first.name, l.entry.name
            ));
        }
    }
    for l in located {
        let path = same_path(&l.entry.name);
        let folders = path.match_indices('/').map(|(i, _)| &path[..i]);
        if let Some(file) = folders.filter_map(|f| seen.get(f)).find(|f| !f.is_dir()) {
            return Err(format!("entry {:?} is a file, and entry {:?} is inside it", file.name, l.entry.name));
        }
    }
    Ok(())
}
