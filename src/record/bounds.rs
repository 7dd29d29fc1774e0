//! A walk over a file's top-level MCAP records before the main read, so that nothing damaged
//! or crafted reaches it: every record must fit in the file and parse; every chunk must
//! declare a known compression and an uncompressed size under [`MAX_CHUNK_BYTES`], and
//! decompress, match its CRC and hold only records that parse; attachments must match their
//! CRC; the data section and the summary section are checked against their CRCs where the
//! writer set them. The main read is given only the records that passed.
//!
//! A damaged record whose own length fits is left out whole and the walk goes on after it. A
//! length that cannot be trusted is resynchronised by scanning forward for the next record
//! that proves itself: a chunk that decompresses to records under a matching CRC (a false
//! match by chance needs a 32-bit CRC collision on top of a sound header), or the summary
//! section the footer points at. So every readable chunk is kept, before and after damage,
//! and what was left out is listed as [`Damage`] with its byte range and, for chunks, the time
//! span its header claims.
//!
//! Why: one flipped bit in a chunk's size made every recording command abort with
//! `memory allocation of 6876556179756643192 bytes failed`; a record length of `u64::MAX`
//! panicked in the `mcap` crate's linear reader; a chunk with a wrong CRC was read as data and
//! `recover` wrote fresh CRCs over it; and everything after the first damage was dropped
//! (701 of 4,908 messages kept, where Python's indexed reader reads 4,208).

use mcap::records::op;

/// Largest uncompressed chunk accepted (bytes). glovetwin's recorder writes chunks of about
/// 1 MiB; other tools' defaults are a few MiB. 256 MiB leaves room for any sane writer while
/// keeping a bomb (a few KB that claim gigabytes) an error, not an allocation. The same bound
/// holds for every record inside a chunk.
pub const MAX_CHUNK_BYTES: u64 = 256 * 1024 * 1024;

/// Largest ratio of a chunk's uncompressed to compressed size accepted, above
/// [`RATIO_FREE_BYTES`]. glovetwin's chunks compress 3–5× (the committed recording); only
/// degenerate data (one byte repeated) compresses past 1000×, and a 48 KB bomb claiming 3 GB
/// is 65,000×. So a bomb is an error after its header is read, not a 256 MiB allocation per
/// chunk.
pub const MAX_COMPRESSION_RATIO: u64 = 1000;
/// Uncompressed size up to which any ratio is accepted (a tiny chunk of repeated values).
pub const RATIO_FREE_BYTES: u64 = 1024 * 1024;

const MAGIC_LEN: usize = 8;
/// Opcode byte + record length.
const RECORD_HEADER: usize = 9;
/// A footer record: its header and its 20-byte body.
const FOOTER_LEN: usize = RECORD_HEADER + 20;
/// Compressions the reader can decompress (`""` is none).
const COMPRESSIONS: [&str; 3] = ["", "zstd", "lz4"];

/// A stretch of a file that was left out of the read, and why.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Damage {
    /// Byte offset where it starts.
    pub offset: u64,
    /// Bytes left out from `offset` (0 for a section whose CRC alone is wrong: its records
    /// were read, each sound on its own).
    pub bytes: u64,
    /// What was there: `chunk`, `attachment`, `record`, `data section`, `summary section`.
    pub record: &'static str,
    /// For a chunk: the log-time span (ns) its header claims for the messages it held.
    pub span_ns: Option<(u64, u64)>,
    /// Why it was left out.
    pub why: String,
}

impl std::fmt::Display for Damage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} at byte {}", self.record, self.offset)?;
        if self.bytes > 0 {
            write!(f, " ({} bytes", self.bytes)?;
            if let Some((from, to)) = self.span_ns {
                write!(
                    f,
                    ", messages {:.3}–{:.3} s",
                    from as f64 * 1e-9,
                    to as f64 * 1e-9
                )?;
            }
            write!(f, ") skipped")?;
        }
        write!(f, ": {}", self.why)
    }
}

/// Why one top-level record was left out: it does not parse, or a chunk's header, contents or
/// CRC do not hold (the text of [`Damage::why`]).
#[derive(Debug, thiserror::Error)]
enum RecordFault {
    /// The record (or, for a chunk, the crate's reader over it) does not parse, or its CRC is
    /// wrong.
    #[error(transparent)]
    Parse(#[from] mcap::McapError),
    /// A record inside a chunk does not parse.
    #[error("a record inside: {0}")]
    Inner(#[source] mcap::McapError),
    /// The chunk ends before the header field named.
    #[error("too short for its {0}")]
    Short(&'static str),
    /// The compression name's length runs past the chunk.
    #[error("compression name runs past the chunk")]
    NameRunsPast,
    /// The compression name is not UTF-8.
    #[error("compression name is not text")]
    NameNotText,
    /// A compression the reader cannot decompress.
    #[error("unknown compression '{}'", .name.escape_debug())]
    Compression {
        /// The name the chunk gives.
        name: String,
    },
    /// An uncompressed size over [`MAX_CHUNK_BYTES`].
    #[error("declares {0} uncompressed bytes, over the {MAX_CHUNK_BYTES}-byte limit")]
    TooLarge(u64),
    /// The records' length runs past the chunk.
    #[error("its records claim {0} bytes, past the chunk's end")]
    RecordsPastEnd(u64),
    /// An uncompressed size over [`MAX_COMPRESSION_RATIO`] times the compressed one.
    #[error(
        "{records} compressed bytes claim {uncompressed} uncompressed, over {MAX_COMPRESSION_RATIO} times as many: a bomb, not a recording"
    )]
    Bomb {
        /// The compressed records' length (bytes).
        records: u64,
        /// The uncompressed size declared (bytes).
        uncompressed: u64,
    },
    /// An uncompressed chunk whose two sizes differ.
    #[error("uncompressed, yet it declares {uncompressed} bytes for {records} bytes of records")]
    SizeMismatch {
        /// The records' length (bytes).
        records: u64,
        /// The uncompressed size declared (bytes).
        uncompressed: u64,
    },
}

/// What of a file the reader may be given.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Sound {
    /// The file's records that passed, in file order, starting with its magic; a file cut off
    /// mid-record keeps its cut tail, so the reader reports the truncation.
    pub bytes: Vec<u8>,
    /// What was left out, in file order.
    pub damage: Vec<Damage>,
}

/// The records of `bytes` (which starts with the 8-byte magic) that are safe to read.
pub fn sound_records(bytes: &[u8]) -> Sound {
    let mut out = Sound {
        bytes: bytes[..MAGIC_LEN.min(bytes.len())].to_vec(),
        damage: Vec::new(),
    };
    let summary_start = summary_start(bytes);
    let mut pos = MAGIC_LEN;
    while pos < bytes.len() {
        let (opcode, Some(length)) = (bytes[pos], read_u64(bytes, pos + 1)) else {
            // A cut-off record header: the reader says "truncated".
            out.bytes.extend_from_slice(&bytes[pos..]);
            break;
        };
        let body = pos + RECORD_HEADER;
        let available = bytes.len().saturating_sub(body) as u64;
        if length > available {
            let next = resync(bytes, pos + 1, summary_start);
            if next.is_none() && length <= available.saturating_add(MAX_CHUNK_BYTES) {
                // Cut off mid-record with nothing sound after: an ordinary truncation.
                out.bytes.extend_from_slice(&bytes[pos..]);
                break;
            }
            let to = next.unwrap_or(bytes.len());
            out.damage.push(Damage {
                offset: pos as u64,
                bytes: (to - pos) as u64,
                record: "record",
                span_ns: None,
                why: format!("its length ({length} bytes) runs past the end of the file"),
            });
            pos = to;
            continue;
        }
        let end = body + length as usize;
        let record = &bytes[pos..end];
        if !known_opcode(opcode) {
            // A reserved opcode: a newer writer's record or a damaged one; either way nothing
            // this reader can use. Its length fits, so the walk goes on after it.
            out.damage.push(Damage {
                offset: pos as u64,
                bytes: record.len() as u64,
                record: "record",
                span_ns: None,
                why: format!("unknown record type 0x{opcode:02x}"),
            });
            pos = end;
            continue;
        }
        match check_record(record) {
            Ok(()) => out.bytes.extend_from_slice(record),
            Err(fault) => out.damage.push(Damage {
                offset: pos as u64,
                bytes: record.len() as u64,
                record: record_name(opcode),
                span_ns: (opcode == op::CHUNK)
                    .then(|| {
                        Some((
                            read_u64(record, body - pos)?,
                            read_u64(record, body - pos + 8)?,
                        ))
                    })
                    .flatten(),
                why: fault.to_string(),
            }),
        }
        if opcode == op::DATA_END && out.damage.is_empty() {
            out.damage.extend(check_data_section(bytes, pos, record));
        }
        if opcode == op::FOOTER {
            out.damage.extend(check_summary_section(bytes, record));
            out.bytes.extend_from_slice(&bytes[end..]);
            break;
        }
        pos = end;
    }
    out
}

/// Opcodes of the MCAP spec, and the private range (0x80 and up) that readers skip; the rest
/// (0x00, 0x10–0x7f) is reserved.
fn known_opcode(opcode: u8) -> bool {
    (op::HEADER..=op::DATA_END).contains(&opcode) || opcode >= 0x80
}

fn record_name(opcode: u8) -> &'static str {
    match opcode {
        op::CHUNK => "chunk",
        op::ATTACHMENT => "attachment",
        _ => "record",
    }
}

/// The first offset at or after `from` where a record proves itself: a whole, sound chunk,
/// or the summary section the footer points at.
fn resync(bytes: &[u8], from: usize, summary_start: Option<usize>) -> Option<usize> {
    let summary = summary_start.filter(|&s| s >= from);
    let limit = summary.unwrap_or(bytes.len());
    (from..limit)
        .filter(|&q| bytes[q] == op::CHUNK)
        .find(|&q| {
            read_u64(bytes, q + 1)
                .and_then(|len| (q + RECORD_HEADER).checked_add(usize::try_from(len).ok()?))
                .filter(|&end| end <= bytes.len())
                .is_some_and(|end| check_record(&bytes[q..end]).is_ok())
        })
        .or(summary)
}

/// The summary section's start, from a footer that is where it should be.
fn summary_start(bytes: &[u8]) -> Option<usize> {
    let at = bytes.len().checked_sub(MAGIC_LEN + FOOTER_LEN)?;
    if bytes[at] != op::FOOTER || read_u64(bytes, at + 1) != Some(20) {
        return None;
    }
    let start = usize::try_from(read_u64(bytes, at + RECORD_HEADER)?).ok()?;
    (start >= MAGIC_LEN && start < at).then_some(start)
}

/// One whole top-level record (header included): does it parse, and hold what it claims?
fn check_record(record: &[u8]) -> Result<(), RecordFault> {
    let opcode = record[0];
    let body = &record[RECORD_HEADER..];
    if opcode != op::CHUNK {
        mcap::parse_record(opcode, body)?;
        return Ok(());
    }
    check_chunk_header(body)?;
    // The crate's own reader over this one chunk: it decompresses (bounded by the header
    // checked above) and checks the CRC; every record inside must then parse.
    let options = mcap::sans_io::LinearReaderOptions::default()
        .with_skip_start_magic(true)
        .with_skip_end_magic(true)
        .with_validate_chunk_crcs(true)
        .with_record_length_limit(MAX_CHUNK_BYTES as usize);
    let mut reader = mcap::sans_io::LinearReader::new_with_options(options);
    let mut rest = record;
    while let Some(event) = reader.next_event() {
        use mcap::sans_io::LinearReadEvent;
        match event? {
            LinearReadEvent::ReadRequest(need) => {
                let len = need.min(rest.len());
                reader.insert(len).copy_from_slice(&rest[..len]);
                reader.notify_read(len);
                rest = &rest[len..];
            }
            LinearReadEvent::Record { data, opcode } => {
                mcap::parse_record(opcode, data).map_err(RecordFault::Inner)?;
            }
        }
    }
    Ok(())
}

/// A chunk's declared sizes and compression, checked against its own record and the limit.
fn check_chunk_header(chunk: &[u8]) -> Result<(), RecordFault> {
    let uncompressed = read_u64(chunk, 16).ok_or(RecordFault::Short("header"))?;
    if uncompressed > MAX_CHUNK_BYTES {
        return Err(RecordFault::TooLarge(uncompressed));
    }
    let name_len = read_u32(chunk, 28).ok_or(RecordFault::Short("compression name"))? as usize;
    let name = chunk
        .get(32..32usize.saturating_add(name_len))
        .ok_or(RecordFault::NameRunsPast)?;
    let name = std::str::from_utf8(name).map_err(|_| RecordFault::NameNotText)?;
    if !COMPRESSIONS.contains(&name) {
        return Err(RecordFault::Compression {
            name: name.to_string(),
        });
    }
    let records_at = 32 + name_len;
    let records = read_u64(chunk, records_at).ok_or(RecordFault::Short("records' length"))?;
    if records > (chunk.len() - (records_at + 8).min(chunk.len())) as u64 {
        return Err(RecordFault::RecordsPastEnd(records));
    }
    let bound = records
        .saturating_mul(MAX_COMPRESSION_RATIO)
        .max(RATIO_FREE_BYTES);
    if uncompressed > bound {
        return Err(RecordFault::Bomb {
            records,
            uncompressed,
        });
    }
    if name.is_empty() && records != uncompressed {
        return Err(RecordFault::SizeMismatch {
            records,
            uncompressed,
        });
    }
    Ok(())
}

/// The data-end record's CRC (when set) over everything before it. Checked only when no
/// record was left out: then a mismatch means a record that has no CRC of its own (a schema,
/// channel or metadata record outside the chunks) was altered.
fn check_data_section(bytes: &[u8], data_end_at: usize, record: &[u8]) -> Option<Damage> {
    let saved = read_u32(record, RECORD_HEADER)?;
    let calculated = crc32fast::hash(&bytes[..data_end_at]);
    (saved != 0 && saved != calculated).then(|| Damage {
        offset: 0,
        bytes: 0,
        record: "data section",
        span_ns: None,
        why: format!(
            "CRC {calculated:08x} where {saved:08x} was written: a record without a CRC of \
             its own (schema, channel, metadata) was altered"
        ),
    })
}

/// The footer's summary CRC (when set) over the summary section and the footer's start.
fn check_summary_section(bytes: &[u8], footer: &[u8]) -> Option<Damage> {
    let footer_at = bytes.len().checked_sub(footer.len() + MAGIC_LEN)?;
    let start = usize::try_from(read_u64(footer, RECORD_HEADER)?).ok()?;
    let saved = read_u32(footer, RECORD_HEADER + 16)?;
    if start == 0 || saved == 0 || start > footer_at {
        return None;
    }
    let calculated = crc32fast::hash(&bytes[start..footer_at + FOOTER_LEN - 4]);
    (saved != calculated).then(|| Damage {
        offset: start as u64,
        bytes: 0,
        record: "summary section",
        span_ns: None,
        why: format!("CRC {calculated:08x} where {saved:08x} was written"),
    })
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
        let mut pos = MAGIC_LEN;
        while let Some(len) = read_u64(bytes, pos + 1) {
            if bytes[pos] == op::CHUNK {
                out.push(pos);
            }
            if bytes[pos] == op::FOOTER {
                break;
            }
            pos += RECORD_HEADER + len as usize;
        }
        out
    }

    fn chunk_len(b: &[u8], at: usize) -> usize {
        RECORD_HEADER + read_u64(b, at + 1).unwrap() as usize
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
    fn a_damaged_chunk_is_skipped_whole_with_its_time_span() {
        let b = fixture();
        let at = chunks(&b)[2];
        let len = chunk_len(&b, at);
        let mut bomb = b.clone();
        bomb[at + 9 + 16..at + 9 + 24].copy_from_slice(&6_876_556_179_756_643_192u64.to_le_bytes());
        let mut renamed = b.clone();
        renamed[at + 9 + 32] = b'Z';
        let mut bad_crc = b.clone();
        bad_crc[at + 9 + 24] ^= 1;
        for (damaged, why) in [
            (bomb, "limit"),
            (renamed, "unknown compression"),
            (bad_crc, "CRC"),
        ] {
            let s = sound_records(&damaged);
            assert_eq!(s.bytes.len(), b.len() - len, "{why}");
            assert_eq!(s.damage.len(), 1, "{:?}", s.damage);
            let d = &s.damage[0];
            assert!(d.why.contains(why), "{d}");
            assert_eq!(
                (d.offset, d.bytes, d.record),
                (at as u64, len as u64, "chunk")
            );
            let (from, to) = d.span_ns.unwrap();
            assert!(from > 0 && to >= from, "{d}");
            assert!(d.to_string().contains("messages"), "{d}");
        }
    }

    #[test]
    fn a_wild_length_is_resynchronised_at_the_next_sound_chunk() {
        let b = fixture();
        let c = chunks(&b);
        let mut huge = b.clone();
        huge[c[2] + 1..c[2] + 9].copy_from_slice(&u64::MAX.to_le_bytes());
        let s = sound_records(&huge);
        // The chunk and the message indexes after it, up to the next chunk.
        assert!(c[3] - c[2] > chunk_len(&b, c[2]));
        assert_eq!(s.bytes.len(), b.len() - (c[3] - c[2]));
        assert_eq!(s.damage.len(), 1, "{:?}", s.damage);
        assert_eq!(s.damage[0].bytes as usize, c[3] - c[2]);
        assert!(s.damage[0].why.contains("past the end"));
        // An opcode that names no record: that record is left out, the walk goes on after it.
        let mut unknown = b.clone();
        unknown[c[1]] = 0x42;
        let s = sound_records(&unknown);
        assert_eq!(s.bytes.len(), b.len() - chunk_len(&b, c[1]));
        assert!(s.damage[0].why.contains("0x42"));
    }

    #[test]
    fn a_chunk_claiming_more_than_its_bytes_can_hold_is_a_bomb() {
        let b = fixture();
        let at = chunks(&b)[1];
        // Compressed records of ~40 KB claiming 200 MiB: under the chunk limit, but 5000×.
        let mut bomb = b.clone();
        bomb[at + 9 + 16..at + 9 + 24].copy_from_slice(&(200u64 << 20).to_le_bytes());
        let s = sound_records(&bomb);
        assert_eq!(s.damage.len(), 1, "{:?}", s.damage);
        assert!(s.damage[0].why.contains("a bomb"), "{}", s.damage[0]);
    }

    #[test]
    fn a_cut_file_is_an_ordinary_truncation() {
        let b = fixture();
        let cut = &b[..b.len() / 2];
        let s = sound_records(cut);
        assert_eq!(s.bytes, cut);
        assert!(s.damage.is_empty());
    }

    #[test]
    fn the_section_crcs_catch_what_has_no_crc_of_its_own() {
        let b = fixture();
        let c = chunks(&b);
        // A byte of a record before the first chunk (the header, a schema or metadata) that
        // still parses: only the data section's CRC notices it.
        let at = (MAGIC_LEN + RECORD_HEADER..c[0])
            .find(|&i| b[i].is_ascii_lowercase())
            .unwrap();
        let mut altered = b.clone();
        altered[at] = altered[at].to_ascii_uppercase();
        let s = sound_records(&altered);
        assert!(
            s.damage.iter().any(|d| d.record == "data section"),
            "{:?}",
            s.damage
        );
        let mut summary = b.clone();
        let start = summary_start(&b).unwrap();
        summary[start + 20] ^= 0x10;
        let s = sound_records(&summary);
        assert!(
            s.damage.iter().any(|d| d.record == "summary section"),
            "{:?}",
            s.damage
        );
    }
}
