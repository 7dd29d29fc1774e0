//! A walk over a file's top-level MCAP records before the `mcap` crate reads them, so that a
//! damaged or crafted length cannot make it allocate without bound: every record must fit in
//! the file, and every chunk must declare a known compression and an uncompressed size under
//! [`MAX_CHUNK_BYTES`]. The reader is then given only the sound prefix; what follows the first
//! unsound record is reported as the reason the recording stops there.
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

/// The length of the longest prefix of `bytes` (which starts with the 8-byte magic) whose
/// top-level records are all sound, and why the walk stopped before the end, if it did.
pub fn sound_prefix(bytes: &[u8]) -> (usize, Option<String>) {
    let mut pos = 8;
    while pos < bytes.len() {
        let Some(length) = read_u64(bytes, pos + 1) else {
            return (pos, None); // a cut-off record header: the reader says "truncated"
        };
        let body = pos + 9;
        let available = (bytes.len() - body.min(bytes.len())) as u64;
        if length > available {
            if length > available.saturating_add(MAX_CHUNK_BYTES) {
                return (
                    pos,
                    Some(format!(
                        "record at byte {pos} claims {length} bytes, past the end of the file"
                    )),
                );
            }
            return (pos, None); // cut off mid-record: an ordinary truncation
        }
        let end = body + length as usize;
        if bytes[pos] == OP_CHUNK
            && let Err(why) = check_chunk(&bytes[body..end])
        {
            return (pos, Some(format!("chunk at byte {pos}: {why}")));
        }
        if bytes[pos] == OP_FOOTER {
            return (bytes.len(), None);
        }
        pos = end;
    }
    (pos.min(bytes.len()), None)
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
        assert_eq!(sound_prefix(&b), (b.len(), None));
        assert!(chunks(&b).len() > 3);
    }

    #[test]
    fn a_chunk_claiming_huge_sizes_stops_the_walk_there() {
        let b = fixture();
        let at = chunks(&b)[2];
        let mut bomb = b.clone();
        bomb[at + 9 + 16..at + 9 + 24].copy_from_slice(&6_876_556_179_756_643_192u64.to_le_bytes());
        let (end, why) = sound_prefix(&bomb);
        assert_eq!(end, at);
        assert!(why.is_some_and(|w| w.contains("limit")));
        let mut renamed = b.clone();
        renamed[at + 9 + 32] = b'Z';
        let (end, why) = sound_prefix(&renamed);
        assert_eq!(end, at);
        assert!(why.is_some_and(|w| w.contains("unknown compression")));
        let mut huge = b;
        huge[at + 1..at + 9].copy_from_slice(&u64::MAX.to_le_bytes());
        let (end, why) = sound_prefix(&huge);
        assert_eq!(end, at);
        assert!(why.is_some_and(|w| w.contains("past the end")));
    }

    #[test]
    fn a_cut_file_is_an_ordinary_truncation() {
        let b = fixture();
        let cut = &b[..b.len() / 2];
        let (end, why) = sound_prefix(cut);
        assert!(end <= cut.len() && end > 8);
        assert!(why.is_none());
    }
}
