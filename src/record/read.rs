//! Reading recordings back, whole or truncated, and rewriting a damaged one.

use std::collections::BTreeMap;
use std::path::Path;

use serde::de::DeserializeOwned;

use super::RecordError;
use super::write::{Recorder, SessionMetadata};

const MAGIC: &[u8] = b"\x89MCAP0\r\n";

/// What a recording holds on one topic, gathered from the messages actually read (so a
/// truncated file counts only what survived).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct TopicInfo {
    /// Schema name (`foxglove.*` or `glovetwin.*`); empty when the channel has no schema.
    pub schema: String,
    /// How the schema is written: `protobuf` or `jsonschema` (empty without a schema).
    pub schema_encoding: String,
    /// How each message is encoded: `protobuf` or `json`.
    pub message_encoding: String,
    /// Number of messages read.
    pub count: usize,
    /// Earliest log time (ns of session time).
    pub first_ns: u64,
    /// Latest log time (ns of session time).
    pub last_ns: u64,
}

/// Everything read from one file.
#[derive(Clone, Debug)]
pub struct Recording {
    /// The file it was read from, as displayed (names it in errors).
    pub path: String,
    /// Metadata records by name (`glovetwin.session` holds the session's parameters).
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// Attachments: name, media type, bytes.
    pub attachments: Vec<(String, String, Vec<u8>)>,
    /// Per topic name: schema, encodings, message count and time span.
    pub topics: BTreeMap<String, TopicInfo>,
    /// Every message, in file order: topic, log time (ns), payload.
    pub messages: Vec<(String, u64, Vec<u8>)>,
    /// Set when reading stopped before the end of a well-formed file, or left damage out: why.
    pub truncated: Option<String>,
    /// What was left out as damaged (byte range, chunk time span, why), in file order.
    pub damage: Vec<super::bounds::Damage>,
    /// Schemas by name: encoding and data (for rewriting).
    schemas: BTreeMap<String, (String, Vec<u8>)>,
}

impl Recording {
    /// The session metadata (empty when the file has none).
    pub fn session(&self) -> BTreeMap<String, String> {
        self.metadata
            .get("glovetwin.session")
            .cloned()
            .unwrap_or_default()
    }

    /// Decodes every JSON message of `topic`; a message that does not decode is an error that
    /// names the topic and its index.
    pub fn json<T: DeserializeOwned>(&self, topic: &str) -> Result<Vec<T>, RecordError> {
        self.messages
            .iter()
            .filter(|(t, _, _)| t == topic)
            .enumerate()
            .map(|(i, (_, _, data))| {
                serde_json::from_slice(data).map_err(|e| RecordError::Mcap {
                    path: self.path.clone(),
                    message: format!("{topic} message {i}: {e}"),
                })
            })
            .collect()
    }

    /// The tool targets on `/tool/target` in time order: (log time s, `base_from_target`).
    /// A message that does not decode to a finite pose is left out (the one decoder of the
    /// topic: `eval`, the frame timeline and the LeRobot export read it here).
    pub fn tool_targets(&self) -> Vec<(f64, crate::robot::Pose)> {
        use prost::Message;
        let mut targets: Vec<(f64, crate::robot::Pose)> = self
            .messages
            .iter()
            .filter(|(t, _, _)| t == super::topics::TOOL_TARGET)
            .filter_map(|(_, ns, data)| {
                let m = foxglove::messages::PoseInFrame::decode(data.as_slice()).ok()?;
                let pose = super::foxglove::pose_from_foxglove(&m.pose?)?;
                Some((*ns as f64 * 1e-9, pose))
            })
            .collect();
        targets.sort_by(|a, b| a.0.total_cmp(&b.0));
        targets
    }

    /// Session duration covered by messages (s).
    pub fn duration(&self) -> f64 {
        let first = self.topics.values().map(|t| t.first_ns).min().unwrap_or(0);
        let last = self.topics.values().map(|t| t.last_ns).max().unwrap_or(0);
        last.saturating_sub(first) as f64 * 1e-9
    }
}

/// The records of a file, chunks unpacked, through the `mcap` crate's sans-IO reader with
/// every record bounded by [`super::bounds::MAX_CHUNK_BYTES`] (its `ChunkFlattener` sets no
/// record limit: a corrupt length inside a chunk asked for exabytes). It is given only what
/// [`super::bounds::sound_records`] passed, CRCs checked there.
struct Records<'a> {
    buf: &'a [u8],
    reader: mcap::sans_io::LinearReader,
}

impl<'a> Records<'a> {
    fn new(buf: &'a [u8]) -> Self {
        let options = mcap::sans_io::LinearReaderOptions::default()
            .with_skip_end_magic(true)
            .with_record_length_limit(super::bounds::MAX_CHUNK_BYTES as usize);
        Self {
            buf,
            reader: mcap::sans_io::LinearReader::new_with_options(options),
        }
    }
}

impl Iterator for Records<'_> {
    type Item = mcap::McapResult<mcap::records::Record<'static>>;

    fn next(&mut self) -> Option<Self::Item> {
        use mcap::sans_io::LinearReadEvent;
        while let Some(event) = self.reader.next_event() {
            match event {
                Ok(LinearReadEvent::ReadRequest(need)) => {
                    let len = need.min(self.buf.len());
                    self.reader.insert(len).copy_from_slice(&self.buf[..len]);
                    self.reader.notify_read(len);
                    self.buf = &self.buf[len..];
                }
                Ok(LinearReadEvent::Record { data, opcode }) => {
                    return Some(mcap::parse_record(opcode, data).map(|r| r.into_owned()));
                }
                Err(e) => return Some(Err(e)),
            }
        }
        None
    }
}

type Schemas = BTreeMap<u16, (String, String, Vec<u8>)>;
type Channels = BTreeMap<u16, (String, u16, String)>;
/// A message as read: channel id, log time (ns), payload.
type RawMessage = (u16, u64, Vec<u8>);

/// Appends a message on a known channel, counting it on its topic.
fn add_message(
    rec: &mut Recording,
    schemas: &Schemas,
    channels: &Channels,
    (channel, log_time, data): RawMessage,
) {
    let Some((topic, schema_id, encoding)) = channels.get(&channel) else {
        return;
    };
    let (schema, schema_encoding) = schemas
        .get(schema_id)
        .map(|s| (s.0.clone(), s.1.clone()))
        .unwrap_or_default();
    let info = rec.topics.entry(topic.clone()).or_insert(TopicInfo {
        schema,
        schema_encoding,
        message_encoding: encoding.clone(),
        count: 0,
        first_ns: log_time,
        last_ns: log_time,
    });
    info.count += 1;
    info.first_ns = info.first_ns.min(log_time);
    info.last_ns = info.last_ns.max(log_time);
    rec.messages.push((topic.clone(), log_time, data));
}

/// Puts messages whose channel was defined only later (in the summary, after a skipped
/// chunk) back where they stood in the file; returns how many still have no channel.
fn place_orphans(
    rec: &mut Recording,
    schemas: &Schemas,
    channels: &Channels,
    orphans: Vec<(usize, RawMessage)>,
) -> usize {
    if orphans.is_empty() {
        return 0;
    }
    let total = orphans.len();
    let later = std::mem::take(&mut rec.messages);
    let mut orphans = orphans.into_iter().peekable();
    let mut placed = 0;
    for (i, message) in later.into_iter().enumerate() {
        while let Some((_, m)) = orphans.next_if(|(at, _)| *at <= i) {
            placed += usize::from(channels.contains_key(&m.0));
            add_message(rec, schemas, channels, m);
        }
        rec.messages.push(message);
    }
    for (_, m) in orphans {
        placed += usize::from(channels.contains_key(&m.0));
        add_message(rec, schemas, channels, m);
    }
    total - placed
}

/// Largest recording read (bytes): it is read into memory whole. A 14 s demo records about
/// 0.5 MB and an hour of teleop about 130 MB; frames added on `/camera/image` take about
/// 150 kB each.
pub const MAX_RECORDING_BYTES: u64 = 8 * 1024 * 1024 * 1024;

/// Reads a recording file.
pub fn read(path: &Path) -> Result<Recording, RecordError> {
    let io = |source| RecordError::Io {
        path: path.display().to_string(),
        source,
    };
    let size = std::fs::metadata(path).map_err(io)?.len();
    if size > MAX_RECORDING_BYTES {
        return Err(RecordError::Mcap {
            path: path.display().to_string(),
            message: format!(
                "the file is {size} bytes, over the limit of {MAX_RECORDING_BYTES} for a recording"
            ),
        });
    }
    let bytes = std::fs::read(path).map_err(io)?;
    read_bytes(&bytes, &path.display().to_string())
}

/// Reads a recording from memory. A file cut off mid-write yields everything up to its last
/// complete chunk, with `truncated` saying why it stopped; a file that is not MCAP is an error.
pub fn read_bytes(bytes: &[u8], path: &str) -> Result<Recording, RecordError> {
    if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
        return Err(RecordError::NotMcap {
            path: path.into(),
            message: "no MCAP magic at the start".into(),
        });
    }
    let mut rec = Recording {
        path: path.into(),
        metadata: BTreeMap::new(),
        attachments: Vec::new(),
        topics: BTreeMap::new(),
        messages: Vec::new(),
        truncated: None,
        damage: Vec::new(),
        schemas: BTreeMap::new(),
    };
    // Only what is sound goes to the reader: no length in the file can make it allocate
    // without bound (see `bounds`).
    let sound = super::bounds::sound_records(bytes);
    let reader = Records::new(&sound.bytes);
    let mut schemas = Schemas::new();
    let mut channels = Channels::new();
    let mut ended = false;
    let mut header = false;
    let mut orphans: Vec<(usize, RawMessage)> = Vec::new();
    for record in reader {
        let record = match record {
            Ok(r) => r,
            Err(e) => {
                rec.truncated = Some(e.to_string());
                break;
            }
        };
        use mcap::records::Record;
        match record {
            Record::Schema { header, data } => {
                rec.schemas.insert(
                    header.name.clone(),
                    (header.encoding.clone(), data.to_vec()),
                );
                schemas.insert(header.id, (header.name, header.encoding, data.into_owned()));
            }
            Record::Channel(c) => {
                channels.insert(c.id, (c.topic, c.schema_id, c.message_encoding));
            }
            Record::Message { header, data } => {
                let known = channels.contains_key(&header.channel_id);
                let message = (header.channel_id, header.log_time, data.into_owned());
                if known {
                    add_message(&mut rec, &schemas, &channels, message);
                } else {
                    // Its channel was defined in a chunk that could not be read: the summary
                    // section at the end of the file may define it again.
                    orphans.push((rec.messages.len(), message));
                }
            }
            Record::Metadata(m) => {
                rec.metadata.insert(m.name, m.metadata);
            }
            Record::Attachment { header, data, .. } => {
                rec.attachments
                    .push((header.name, header.media_type, data.into_owned()))
            }
            Record::DataEnd(_) => ended = true,
            Record::Header(_) => header = true,
            _ => {}
        }
    }
    if !header {
        // Only the magic (or garbage after it): nothing here is a recording.
        return Err(RecordError::NotMcap {
            path: path.into(),
            message: match rec.truncated {
                Some(why) => format!("no header record after the magic ({why})"),
                None => "no header record after the magic".into(),
            },
        });
    }
    let lost = place_orphans(&mut rec, &schemas, &channels, orphans);
    let mut damage: Vec<String> = sound.damage.iter().map(|d| d.to_string()).collect();
    if lost > 0 {
        damage.push(format!(
            "{lost} messages on channels no readable record defines were left out"
        ));
    }
    rec.damage = sound.damage;
    if !damage.is_empty() {
        let why = format!("damaged: {}", damage.join("; "));
        rec.truncated = Some(match rec.truncated.take() {
            Some(t) => format!("{why}; then {t}"),
            None => why,
        });
    }
    if rec.truncated.is_none() && !ended {
        rec.truncated =
            Some("the file ends before its data-end record (the session did not finish)".into());
    }
    if rec.truncated.is_none() && !bytes.ends_with(MAGIC) {
        rec.truncated = Some("the data is complete but the file does not end with the MCAP magic (its summary or footer is cut)".into());
    }
    Ok(rec)
}

/// Reads a damaged or truncated recording and writes everything that could be read to `out`
/// as a well-formed, indexed file. Returns what was recovered.
///
/// `out` may not be `input` (nor a link to it): what could not be read would be lost. It is
/// written beside its place and renamed when complete.
pub fn recover(input: &Path, out: &Path) -> Result<Recording, RecordError> {
    crate::files::ensure_not_input(out, &[input])?;
    let rec = read(input)?;
    let mut metadata = SessionMetadata {
        entries: rec.session(),
    };
    if let Some(why) = &rec.truncated {
        metadata
            .set("recovered_from", input.display().to_string())
            .set("recovery_reason", why.clone());
    }
    rewrite(&rec, out, &metadata, &[])?;
    Ok(rec)
}

/// Writes `rec` to `out` with every message as it was plus `images` (session time, PNG) on
/// `/camera/image`, in time order. Images already in `rec` are replaced. `out` is written
/// beside its place and renamed when complete, so it may be the recording `rec` was read
/// from (a session adding frames to its own recording).
pub fn rewrite_with_images(
    rec: &Recording,
    out: &Path,
    images: &[(f64, Vec<u8>)],
) -> Result<(), RecordError> {
    let metadata = SessionMetadata {
        entries: rec.session(),
    };
    rewrite(rec, out, &metadata, images)
}

fn rewrite(
    rec: &Recording,
    out: &Path,
    metadata: &SessionMetadata,
    images: &[(f64, Vec<u8>)],
) -> Result<(), RecordError> {
    let tmp = crate::files::temporary_beside(out)?;
    let mut writer = Recorder::create(tmp.path(), metadata, &rec.attachments)?;
    let mut images = images.iter().peekable();
    for (topic, log_time, data) in &rec.messages {
        if topic == super::topics::CAMERA_IMAGE {
            continue;
        }
        while let Some((t, png)) = images.next_if(|(t, _)| (t * 1e9).round() as u64 <= *log_time) {
            writer.image(*t, "camera", png.clone())?;
        }
        let info = &rec.topics[topic];
        let schema = rec
            .schemas
            .get(&info.schema)
            .map(|(enc, data)| (info.schema.clone(), enc.clone(), data.clone()));
        writer.raw(topic, &info.message_encoding, schema, *log_time, data)?;
    }
    for (t, png) in images {
        writer.image(*t, "camera", png.clone())?;
    }
    writer.finish()?;
    Ok(crate::files::rename_into_place(tmp, out)?)
}
