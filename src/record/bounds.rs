//! A walk over a file's top-level MCAP records before the `mcap` crate reads them, so that a
//! damaged or crafted length cannot make it allocate without bound: every record must fit in
//! the file, and every chunk must declare a known compression and an uncompressed size under
//! [`MAX_CHUNK_BYTES`]. The reader is then given only the sound records: a damaged chunk whose
//! own length fits is skipped and reading goes on after it (the channels it would have
//! defined are usually defined earlier), a length that cannot be trusted ends the walk.
//!
//! Why: one flipped bit in a chunk's size made every recording command abort with
//! `memory allocation of 6876556179756643192 bytes failed` inside the crate's decompression,
//! and a record length of `u64::MAX` panicked in its linear reader.

/// Largest uncompressed chunk accepted (bytes). glovetwin's recorder writes chunks of about
/// 1 MiB; other tools' defaults are a few MiB. 256 MiB leaves room for any sane writer while
/// keeping a bomb (a few KB that claim gigabytes) an error, not an allocation.
pub const MAX_CHUNK_BYTES: u64 = 256 * 1024 * 1024;

const OP_FOOTER: u8 = 0x02;
const OP_CHUNK: u8 = 0x06;
/// Compressions the reader can decompress (`""` is none).
const COMPRESSIONS: [&str; 3] = ["", "zstd", "lz4"];

/// What of a file the reader may be given.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Sound {
    /// The file with every unsound record left out, starting with its magic: the records
    /// before the first one whose length cannot be trusted, less the damaged chunks among
    /// them (a chunk whose own length fits is skipped whole, and reading goes on after it).
    pub bytes: Vec<u8>,
    /// Why records were left out, by byte offset, in file order.
    pub damage: Vec<String>,
}

/// The records of `bytes` (which starts with the 8-byte magic) that are safe to read.
pub fn sound_records(bytes: &[u8]) -> Sound {
    let mut out = Sound {
        bytes: bytes[..8.min(bytes.len())].to_vec(),
        damage: Vec::new(),
    };
    let mut pos = 8;
    while pos < bytes.len() {
        let Some(length) = read_u64(bytes, pos + 1) else {
            // A cut-off record header: the reader says "truncated".
            out.bytes.extend_from_slice(&bytes[pos..]);
            break;
        };
        let body = pos + 9;
        let available = (bytes.len() - body.min(bytes.len())) as u64;
        if length > available {
            if length > available.saturating_add(MAX_CHUNK_BYTES) {
                out.damage.push(format!(
                    "record at byte {pos} claims {length} bytes, past the end of the file"
                ));
            } else {
                // Cut off mid-record: an ordinary truncation, the reader reports it.
                out.bytes.extend_from_slice(&bytes[pos..]);
            }
            break;
        }
        let end = body + length as usize;
        match (bytes[pos], check_chunk(&bytes[body..end])) {
            (OP_CHUNK, Err(why)) => out
                .damage
                .push(format!("chunk at byte {pos} skipped: {why}")),
            _ => out.bytes.extend_from_slice(&bytes[pos..end]),
        }
        if bytes[pos] == OP_FOOTER {
            out.bytes.extend_from_slice(&bytes[end..]);
            break;
        }
        pos = end;
    }
    out
}

/// A chunk's declared sizes and compression, checked against its own record and the limit.
fn check_chunk(chunk: &[u8]) -> Result<(), String> {
    let uncompressed = read_u64(chunk, 16).ok_or("too short for its header")?;
    if uncompressed > MAX_CHUNK_BYTES {
        return Err(format!(
            "declares {uncompressed} uncompressed bytes, over the {MAX_CHUNK_BYTES}-byte limit"
        ));
    }
    let name_len = read_u32(chunk, 28).ok_or("too short for its compression name")? as usize;
    let name = chunk
        .get(32..32usize.saturating_add(name_len))
        .ok_or("compression name runs past the chunk")?;
    let name = std::str::from_utf8(name).map_err(|_| "compression name is not text")?;
    if !COMPRESSIONS.contains(&name) {
        return Err(format!("unknown compression '{}'", name.escape_debug()));
    }
    let records_at = 32 + name_len;
    let records = read_u64(chunk, records_at).ok_or("too short for its records' length")?;
    if records > (chunk.len() - (records_at + 8).min(chunk.len())) as u64 {
        return Err(format!(
            "its records claim {records} bytes, past the chunk's end"
        ));
    }
    Ok(())
}

fn read_u64(bytes: &[u8], at: usize) -> Option<u64> {
    let b = bytes.get(at..at.checked_add(8)?)?;
    Some(u64::from_le_bytes(b.try_into().ok()?))
}

fn read_u32(bytes: &[u8], at: usize) -> Option<u32> {
    let b = bytes.get(at..at.checked_add(4)?)?;
    Some(u32::from_le_bytes(b.try_into().ok()?))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fixture() -> Vec<u8> {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/fixtures/recordings/quick-grasp.mcap"
        );
        std::fs::read(path).unwrap()
    }

    /// Offsets of the top-level chunk records.
    fn chunks(bytes: &[u8]) -> Vec<usize> {
        let mut out = Vec::new();
        let mut pos = 8;
        while let Some(len) = read_u64(bytes, pos + 1) {
            if bytes[pos] == OP_CHUNK {
                out.push(pos);
            }
            if bytes[pos] == OP_FOOTER {
                break;
            }
            pos += 9 + len as usize;
        }
        out
    }

    #[test]
    fn a_whole_file_is_sound_to_its_end() {
        let b = fixture();
        assert_eq!(
            sound_records(&b),
            Sound {
                bytes: b.clone(),
                damage: Vec::new()
            }
        );
        assert!(chunks(&b).len() > 3);
    }

    #[test]
    fn a_damaged_chunk_is_skipped_and_a_wild_length_ends_the_walk() {
        let b = fixture();
        let at = chunks(&b)[2];
        let chunk_len = 9 + read_u64(&b, at + 1).unwrap() as usize;
        let mut bomb = b.clone();
        bomb[at + 9 + 16..at + 9 + 24].copy_from_slice(&6_876_556_179_756_643_192u64.to_le_bytes());
        let s = sound_records(&bomb);
        assert_eq!(s.bytes.len(), b.len() - chunk_len);
        assert!(
            s.damage.len() == 1 && s.damage[0].contains("limit"),
            "{:?}",
            s.damage
        );
        let mut renamed = b.clone();
        renamed[at + 9 + 32] = b'Z';
        let s = sound_records(&renamed);
        assert_eq!(s.bytes.len(), b.len() - chunk_len);
        assert!(s.damage[0].contains("unknown compression"));
        let mut huge = b;
        huge[at + 1..at + 9].copy_from_slice(&u64::MAX.to_le_bytes());
        let s = sound_records(&huge);
        assert_eq!(s.bytes.len(), at);
        assert!(s.damage[0].contains("past the end"));
    }

    #[test]
    fn a_cut_file_is_an_ordinary_truncation() {
        let b = fixture();
        let cut = &b[..b.len() / 2];
        let s = sound_records(cut);
        assert_eq!(s.bytes, cut);
        assert!(s.damage.is_empty());
    }
}
