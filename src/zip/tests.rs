//! The reader and writer of src/zip.rs, on archives built here: what they write reads back,
//! and every kind of hostile archive is refused with a message naming the entry (and the
//! bound), before anything is inflated, or as soon as an entry inflates past its declared size.

use std::borrow::Cow;

use super::*;

fn archive(files: &[(&str, &[u8])]) -> Vec<u8> {
    write(&files.iter().map(|(name, data)| (name.to_string(), data.to_vec())).collect::<Vec<_>>())
}

/// Every entry's content, or the first error.
fn read_all(zip: &[u8]) -> Result<Vec<Vec<u8>>, String> {
    let a = Archive::parse(zip)?;
    a.entries().iter().map(|e| a.read(e).map(Cow::into_owned)).collect()
}

/// Asserts that `zip` is refused by [`Archive::parse`] (before any inflation) with a message
/// containing every one of `words`.
fn refused(zip: &[u8], words: &[&str]) {
    let e = Archive::parse(zip).err().expect("refused");
    assert!(words.iter().all(|w| e.contains(w)), "{e}");
}

/// A one-entry archive of `write` with the method in both headers replaced, and the data
/// changed after its CRC was taken if `corrupt`.
fn broken(name: &str, data: &[u8], method: u16, corrupt: bool) -> Vec<u8> {
    let mut h = Header::stored(name, data);
    h.method = method;
    let mut data = data.to_vec();
    if corrupt {
        data[0] ^= 1;
    }
    assemble(&[(h, &data)])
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
    assert_eq!(crc32_zeros(0xFFFF_FFFF, 100_003) ^ 0xFFFF_FFFF, crc32(&vec![0; 100_003]));
    // In pieces, as an entry is checked while it inflates.
    let (a, b) = data.split_at(12_345);
    assert_eq!(crc32_update(crc32_update(0xFFFF_FFFF, a), b) ^ 0xFFFF_FFFF, crc32(&data));
}

#[test]
fn reads_back_what_it_writes() {
    let a = archive(&[("modelDescription.xml", b"<x/>"), ("binaries/linux64/M.so", b"\x7fELF..."), ("empty", b"")]);
    let parsed = Archive::parse(&a).expect("a valid archive");
    let names: Vec<&str> = parsed.entries().iter().map(|e| e.name.as_str()).collect();
    assert_eq!(names, ["modelDescription.xml", "binaries/linux64/M.so", "empty"]);
    assert_eq!(read_all(&a), Ok(vec![b"<x/>".to_vec(), b"\x7fELF...".to_vec(), Vec::new()]));
    assert_eq!(parsed.find("empty").map(Entry::size), Some(0));
    assert_eq!(archive(&[("a", b"1")]), archive(&[("a", b"1")]), "no time stamp: the same files give the same archive");
    // A comment after the end record is fine; bytes after the comment are not.
    let mut commented = a.clone();
    commented.truncate(a.len() - 2);
    commented.extend_from_slice(&3u16.to_le_bytes());
    commented.extend_from_slice(b"abc");
    assert!(Archive::parse(&commented).is_ok());
    commented.push(0);
    refused(&commented, &["no end-of-central-directory record"]);
}

#[test]
fn reads_deflated_entries_and_data_descriptors() {
    let text = b"<fmiModelDescription/> ".repeat(50);
    let (h, packed) = Header::deflated("modelDescription.xml", &text);
    assert!(packed.len() < text.len(), "the entry is compressed");
    assert_eq!(read_all(&assemble(&[(h.clone(), &packed)])), Ok(vec![text.clone()]));
    // The CRC and the sizes after the data (flag 3), with the descriptor's signature or without,
    // the local header's fields zero.
    for signature in [true, false] {
        let local = Header { flags: 8, crc32: 0, compressed_size: 0, size: 0, ..h.clone() };
        let mut body = local.local();
        body.extend_from_slice(&packed);
        if signature {
            body.extend_from_slice(&DESCRIPTOR_SIGNATURE.to_le_bytes());
        }
        let descriptor_at = body.len();
        for v in [h.crc32, h.compressed_size, h.size] {
            body.extend_from_slice(&v.to_le_bytes());
        }
        let central = Header { flags: 8, ..h.clone() };
        let zip = finish(body.clone(), &[(central.clone(), 0)]);
        assert_eq!(read_all(&zip), Ok(vec![text.clone()]), "signature {signature}");
        // A descriptor that says otherwise.
        body[descriptor_at + 8] ^= 1;
        refused(&finish(body, &[(central, 0)]), &["modelDescription.xml", "data descriptor and the central directory disagree"]);
    }
}

#[test]
fn refuses_bad_deflate_crc_mismatch_and_garbage() {
    let not_deflate = broken("a.txt", b"hello", 8, false);
    assert!(read_all(&not_deflate).is_err(), "stored bytes are no deflate stream of that size");
    assert!(read_all(&broken("b.txt", b"hello", 0, true)).is_err_and(|m| m.contains("b.txt: CRC mismatch")));
    refused(&broken("c.txt", b"hello", 12, false), &["c.txt", "compression method 12"]);
    let mut encrypted = Header::stored("d.txt", b"hello");
    encrypted.flags = 1;
    refused(&assemble(&[(encrypted, b"hello")]), &["d.txt is encrypted"]);
    refused(b"PK\x03\x04 certainly not a whole archive", &["not a ZIP archive"]);
    refused(&[], &["too short"]);
    // Cut anywhere: an error, never a panic.
    let good = archive(&[("a.txt", b"hello")]);
    for n in 0..good.len() {
        assert!(Archive::parse(&good[..n]).is_err(), "cut at {n}");
    }
    // An entry count that hides an entry from readers that count (or shows one more).
    let two = archive(&[("a.txt", b"hello"), ("b.txt", b"world")]);
    for (count, what) in [(1u16, "the end record gives the central directory 102 bytes, its 1 entries take 51"), (3, "bad signature")] {
        let mut bad = two.clone();
        let at = bad.len() - 12;
        bad[at..at + 2].copy_from_slice(&count.to_le_bytes());
        bad[at - 2..at].copy_from_slice(&count.to_le_bytes());
        refused(&bad, &[what]);
    }
    // A central directory pointing past the end.
    let mut bad = good.clone();
    let at = bad.len() - 6;
    bad[at..at + 4].copy_from_slice(&0x7fff_0000u32.to_le_bytes());
    assert!(Archive::parse(&bad).is_err());
}

#[test]
fn zeros_deflate_a_thousand_to_one() {
    for n in [0, 5, 1 << 20, (3 << 20) + 5] {
        let (h, packed) = Header::zeros("z", n);
        assert!(packed.len() as u64 <= 20 + n / 1000, "{n}: {} bytes", packed.len());
        assert_eq!(read_all(&assemble(&[(h, &packed)])), Ok(vec![vec![0; n as usize]]), "{n}");
    }
}

#[test]
fn an_entry_above_the_bound_is_refused_before_it_inflates() {
    let (h, packed) = Header::zeros("resources/big.bin", MAX_ENTRY_SIZE + 1);
    assert!(packed.len() < 200_000, "a thousand to one: {} bytes", packed.len());
    refused(&assemble(&[(h, &packed)]), &["resources/big.bin", "134217729 bytes", "above the bound of 134217728 bytes per entry"]);
}

#[test]
fn entries_above_the_total_bound_are_refused_before_any_inflates() {
    // Five entries of 120 MiB each by their headers (none is inflated, so their data can be a
    // kilobyte): 600 MiB in all.
    let (one, packed) = Header::zeros("x", 1 << 10);
    let entries: Vec<(Header, &[u8])> =
        (0..5).map(|i| (Header { name: format!("resources/{i}.bin"), size: 120 << 20, ..one.clone() }, &packed[..])).collect();
    refused(&assemble(&entries), &["entry resources/4.bin", "above the bound of 536870912 bytes per archive"]);
    assert!(Archive::parse(&assemble(&entries[..4])).is_ok(), "480 MiB are within the bound");
}

/// A writer that counts what it is given.
#[derive(Default)]
struct Count(u64);

impl Write for Count {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0 += buf.len() as u64;
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[test]
fn inflation_stops_at_the_declared_size() {
    // Headers that say 1 MiB (in both places, so the directory is fine) over 64 MiB of zeros.
    let (real, packed) = Header::zeros("resources/liar.bin", 64 << 20);
    let liar = Header { size: 1 << 20, ..real.clone() };
    let zip = assemble(&[(liar, &packed)]);
    let a = Archive::parse(&zip).expect("the headers agree");
    let mut out = Count::default();
    match a.copy_to(&a.entries()[0], &mut out) {
        Err(CopyError::Archive(m)) => assert!(m.contains("resources/liar.bin: inflates to more than the 1048576 bytes its headers declare"), "{m}"),
        other => panic!("expected a refusal, got {other:?}"),
    }
    assert!(out.0 <= 1 << 20, "{} bytes written", out.0);
    // A stream that ends before its declared size, or before the bytes its headers give it.
    let (real, packed) = Header::zeros("resources/short.bin", 1000);
    let short = Header { size: real.size + 1, ..real.clone() };
    assert!(read_all(&assemble(&[(short, &packed)])).is_err_and(|m| m.contains("short.bin: inflates to 1000 bytes, its headers declare 1001")));
    let mut padded = packed.clone();
    padded.extend_from_slice(b"hidden");
    let padded_header = Header { compressed_size: padded.len() as u32, ..real };
    assert!(read_all(&assemble(&[(padded_header, &padded)])).is_err_and(|m| m.contains("deflate stream ends after")));
}

#[test]
fn local_headers_that_disagree_with_the_directory_are_refused() {
    let (h, packed) = Header::deflated("modelDescription.xml", &b"<fmiModelDescription/>".repeat(20));
    let lie = |local: Header| finish([local.local(), packed.clone()].concat(), &[(h.clone(), 0)]);
    refused(&lie(Header { size: h.size + 1, ..h.clone() }), &["modelDescription.xml", "local header and the central directory disagree on the CRC or the sizes"]);
    refused(&lie(Header { crc32: !h.crc32, ..h.clone() }), &["disagree on the CRC"]);
    refused(&lie(Header { name: "modelDescription.xmk".into(), ..h.clone() }), &["disagree on the name"]);
    refused(&lie(Header { method: 0, ..h.clone() }), &["disagree on the method"]);
    assert!(Archive::parse(&lie(h.clone())).is_ok());
}

#[test]
fn overlapping_entries_are_refused() {
    // The zip bomb: one deflated stream (1 MiB of zeros) under ten names, at the same offset.
    let (h, packed) = Header::zeros("resources/bomb0", 1 << 20);
    let mut body = h.local();
    body.extend_from_slice(&packed);
    let central: Vec<(Header, u32)> = (0..10).map(|i| (Header { name: format!("resources/bomb{i}"), ..h.clone() }, 0)).collect();
    refused(&finish(body, &central), &["entries resources/bomb0", "and resources/bomb1", "overlap"]);
    // An entry inside another's data, each with its own local header.
    let inner = Header::stored("b.bin", b"inner");
    let inner_record = [inner.local(), b"inner".to_vec()].concat();
    let outer = Header::stored("a.bin", &inner_record);
    let zip = finish([outer.local(), inner_record.clone()].concat(), &[(outer.clone(), 0), (inner, 30 + 5)]);
    refused(&zip, &["entries a.bin (bytes 0..", "and b.bin (bytes 35..", "overlap"]);
    // Data that runs into the central directory.
    let mut into = archive(&[("a.txt", b"hello")]);
    let first_central = 30 + 5 + 5;
    for at in [18, first_central + 20, 22, first_central + 24] {
        into[at..at + 4].copy_from_slice(&9u32.to_le_bytes());
    }
    let stored_nine = Header { compressed_size: 9, size: 9, ..Header::stored("a.txt", b"hello") };
    assert_eq!(&into[..30], &stored_nine.local()[..30]);
    refused(&into, &["a.txt: its data runs into the central directory"]);
}

#[test]
fn duplicate_names_are_refused() {
    for (a, b) in [
        ("modelDescription.xml", "modelDescription.xml"),
        ("binaries/linux64/M.so", "binaries/linux64/M.so"),
        ("resources/Table.csv", "resources/table.CSV"),
        ("resources/a.txt", "./resources//a.txt"),
        ("resources/x", "resources/x/"),
    ] {
        refused(&archive(&[(a, b"1"), ("other", b""), (b, b"2")]), &[&format!("entries {a:?} and {b:?} are the same path"), "duplicate"]);
    }
    refused(&archive(&[("resources/x", b"1"), ("resources/x/y", b"2")]), &["entry \"resources/x\" is a file, and entry \"resources/x/y\" is inside it"]);
    assert!(Archive::parse(&archive(&[("resources/", b""), ("resources/x", b"1"), ("Resources2/x", b"2")])).is_ok());
    assert_eq!(same_path("./A//b/./C.txt"), "a/b/c.txt");
}

#[test]
fn refuses_paths_outside_the_archive() {
    for name in ["../evil", "/etc/passwd", "a/../../b", "a\\b", "..\\evil", "", "a\0b"] {
        refused(&archive(&[(name, b"x")]), &["not a relative path inside the archive"]);
    }
    assert!(Archive::parse(&archive(&[("./binaries/linux64/M.so", b"x")])).is_ok());
}
