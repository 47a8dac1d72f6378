//! The ULog file format (version 1, as PX4's logger writes it): a reader that streams a
//! file message by message, and a writer for the logs `simulate` makes.
//!
//! A ULog file is a 16-byte header (the magic `ULog` `01 12 35`, the version byte, the
//! start time in µs since boot) and then messages, each `u16 size, u8 type, payload`
//! (little-endian, `size` counting the payload only). The types read here:
//!
//! | type | message | what is kept |
//! |---|---|---|
//! | `B` | flag bits | checked: an unknown *incompatible* flag is an error |
//! | `F` | format | `name:type field;…`, the layout of a topic |
//! | `I` | information | key and raw value |
//! | `P` | parameter | `int32_t` or `float` value |
//! | `A` | add logged | subscription id → (topic, instance) |
//! | `D` | data | subscription id and the packed struct |
//! | `L`, `C` | logging (plain and tagged) | level, time, text |
//! | `O` | dropout | its length in ms |
//! | `S` | sync | checked magic |
//!
//! Others (`M`, `Q`, `R`) are passed over as [`Message::Other`], as the format asks of a
//! reader. A file whose last message is cut short (a log the vehicle stopped writing
//! mid-message) ends at its last complete message: [`UlogReader::truncated_at`] says
//! where. Field layouts ([`Layout`]) are the packed C structs the formats describe (PX4
//! writes its padding as `_paddingN` fields), nested types resolved by name.
//!
//! Chosen over the `yule_log` (a streaming reader) and `px4-ulog` (PX4's reader) crates:
//! both read only, and `simulate` must also write; the format is small and this module
//! adds no dependency and no build time to the `formats` feature.

use std::collections::HashMap;
use std::io::{BufReader, ErrorKind, Read, Write};

use thiserror::Error;

/// The first seven bytes of every ULog file.
pub const MAGIC: [u8; 7] = [b'U', b'L', b'o', b'g', 0x01, 0x12, 0x35];
/// The payload of a sync message.
pub const SYNC_MAGIC: [u8; 8] = [0x2F, 0x73, 0x13, 0x20, 0x25, 0x0C, 0xBB, 0x12];
/// The file format version this module reads and writes.
pub const VERSION: u8 = 1;

/// Why a ULog file could not be read.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum UlogError {
    /// The file could not be opened or read.
    #[error("{path}: cannot read the log: {message}")]
    Io {
        /// The path.
        path: String,
        /// The system's message.
        message: String,
    },
    /// The file does not start with the ULog magic bytes.
    #[error("{path}: not a ULog file: expected the bytes `ULog` 01 12 35 at the start, found {found}")]
    NotUlog {
        /// The path.
        path: String,
        /// What was found (hex).
        found: String,
    },
    /// A message breaks the format.
    #[error("{path}: byte {offset}: {message}")]
    Malformed {
        /// The path.
        path: String,
        /// Byte offset of the message in the file.
        offset: u64,
        /// What is wrong.
        message: String,
    },
}

/// A basic field type of a ULog format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Basic {
    /// `int8_t`
    I8,
    /// `uint8_t`
    U8,
    /// `int16_t`
    I16,
    /// `uint16_t`
    U16,
    /// `int32_t`
    I32,
    /// `uint32_t`
    U32,
    /// `int64_t`
    I64,
    /// `uint64_t`
    U64,
    /// `float`
    F32,
    /// `double`
    F64,
    /// `bool`
    Bool,
    /// `char`
    Char,
}

impl Basic {
    /// The type of a C name (`float`, `uint64_t`, …).
    pub fn from_name(name: &str) -> Option<Basic> {
        Some(match name {
            "int8_t" => Basic::I8,
            "uint8_t" => Basic::U8,
            "int16_t" => Basic::I16,
            "uint16_t" => Basic::U16,
            "int32_t" => Basic::I32,
            "uint32_t" => Basic::U32,
            "int64_t" => Basic::I64,
            "uint64_t" => Basic::U64,
            "float" => Basic::F32,
            "double" => Basic::F64,
            "bool" => Basic::Bool,
            "char" => Basic::Char,
            _ => return None,
        })
    }

    /// Size in bytes.
    pub fn size(self) -> usize {
        match self {
            Basic::I8 | Basic::U8 | Basic::Bool | Basic::Char => 1,
            Basic::I16 | Basic::U16 => 2,
            Basic::I32 | Basic::U32 | Basic::F32 => 4,
            Basic::I64 | Basic::U64 | Basic::F64 => 8,
        }
    }

    /// The value at the start of `b` (at least [`Basic::size`] bytes) as `f64`.
    pub fn read(self, b: &[u8]) -> f64 {
        let a = |n: usize| -> [u8; 8] {
            let mut out = [0u8; 8];
            out[..n].copy_from_slice(&b[..n]);
            out
        };
        match self {
            Basic::I8 => b[0] as i8 as f64,
            Basic::U8 | Basic::Bool | Basic::Char => b[0] as f64,
            Basic::I16 => i16::from_le_bytes([b[0], b[1]]) as f64,
            Basic::U16 => u16::from_le_bytes([b[0], b[1]]) as f64,
            Basic::I32 => i32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Basic::U32 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Basic::I64 => i64::from_le_bytes(a(8)) as f64,
            Basic::U64 => u64::from_le_bytes(a(8)) as f64,
            Basic::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Basic::F64 => f64::from_le_bytes(a(8)),
        }
    }
}

/// One field of a format: `type[len] name`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Field {
    /// The type's name (a basic C type or another format's name).
    pub type_name: String,
    /// The array length (`None` for a scalar).
    pub array: Option<usize>,
    /// The field's name.
    pub name: String,
}

/// A format message: a topic's name and fields.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Format {
    /// The topic (message) name.
    pub name: String,
    /// Its fields in order.
    pub fields: Vec<Field>,
}

impl Format {
    /// Parse `name:type field;type[n] field;…`.
    pub fn parse(text: &str) -> Result<Format, String> {
        let (name, rest) = text.split_once(':').ok_or_else(|| format!("format `{text}` has no `:` after its name"))?;
        let mut fields = Vec::new();
        for item in rest.split(';').filter(|s| !s.trim().is_empty()) {
            let (ty, field) = item
                .trim()
                .rsplit_once(' ')
                .ok_or_else(|| format!("format `{name}`: field `{item}` is not `type name`"))?;
            let (type_name, array) = match ty.split_once('[') {
                Some((t, n)) => {
                    let n = n
                        .strip_suffix(']')
                        .and_then(|n| n.parse::<usize>().ok())
                        .ok_or_else(|| format!("format `{name}`: field `{item}` has a bad array length"))?;
                    (t.to_string(), Some(n))
                }
                None => (ty.to_string(), None),
            };
            fields.push(Field { type_name, array, name: field.to_string() });
        }
        Ok(Format { name: name.to_string(), fields })
    }

    /// The text of the format message.
    pub fn to_text(&self) -> String {
        let mut s = format!("{}:", self.name);
        for f in &self.fields {
            match f.array {
                Some(n) => s.push_str(&format!("{}[{n}] {};", f.type_name, f.name)),
                None => s.push_str(&format!("{} {};", f.type_name, f.name)),
            }
        }
        s
    }
}

/// Where a field of a topic is in its data message: byte offset, type, array length.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Slot {
    /// Byte offset in the struct (after the message id).
    pub offset: usize,
    /// The element type.
    pub basic: Basic,
    /// Number of elements (1 for a scalar).
    pub len: usize,
}

impl Slot {
    /// Element `k` of the field in `data`, or `None` when the message is too short.
    pub fn get(&self, data: &[u8], k: usize) -> Option<f64> {
        let start = self.offset + k * self.basic.size();
        (k < self.len).then_some(())?;
        data.get(start..start + self.basic.size()).map(|b| self.basic.read(b))
    }
}

/// The byte layout of a topic: the offset of each basic field (nested fields named
/// `outer.inner`, array elements of nested types `outer[k].inner`).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Layout {
    slots: HashMap<String, Slot>,
    size: usize,
}

impl Layout {
    /// The layout of format `name` among `formats`; an unknown type is an error.
    pub fn of(formats: &HashMap<String, Format>, name: &str) -> Result<Layout, String> {
        let mut layout = Layout::default();
        layout.size = Self::add(formats, name, "", 0, &mut layout.slots, 0)?;
        Ok(layout)
    }

    fn add(
        formats: &HashMap<String, Format>,
        name: &str,
        prefix: &str,
        base: usize,
        slots: &mut HashMap<String, Slot>,
        depth: usize,
    ) -> Result<usize, String> {
        if depth > 16 {
            return Err(format!("format `{name}` nests itself"));
        }
        let format = formats.get(name).ok_or_else(|| format!("no format message for type `{name}`"))?;
        let mut offset = base;
        for f in &format.fields {
            let len = f.array.unwrap_or(1);
            match Basic::from_name(&f.type_name) {
                Some(basic) => {
                    slots.insert(format!("{prefix}{}", f.name), Slot { offset, basic, len });
                    offset += basic.size() * len;
                }
                None => {
                    for k in 0..len {
                        let inner = match f.array {
                            Some(_) => format!("{prefix}{}[{k}].", f.name),
                            None => format!("{prefix}{}.", f.name),
                        };
                        offset = Self::add(formats, &f.type_name, &inner, offset, slots, depth + 1)?;
                    }
                }
            }
        }
        Ok(offset)
    }

    /// The field `name`, if the topic has it.
    pub fn slot(&self, name: &str) -> Option<Slot> {
        self.slots.get(name).copied()
    }

    /// The struct's size in bytes.
    pub fn size(&self) -> usize {
        self.size
    }
}

/// One message of a ULog file (borrowing the reader's buffer).
#[derive(Debug, Clone, PartialEq)]
pub enum Message<'a> {
    /// A format definition.
    Format(Format),
    /// An information message: `type name` key, raw value.
    Info {
        /// The key (`char[9] sys_name`).
        key: &'a str,
        /// The value's bytes.
        value: &'a [u8],
    },
    /// A parameter (`int32_t` or `float`).
    Parameter {
        /// The parameter's name.
        name: &'a str,
        /// Its value.
        value: f64,
    },
    /// A subscription: data messages with `msg_id` are instance `multi_id` of `topic`.
    AddLogged {
        /// The topic instance.
        multi_id: u8,
        /// The id the data messages carry.
        msg_id: u16,
        /// The topic's format name.
        topic: &'a str,
    },
    /// A data message: the packed struct of subscription `msg_id`.
    Data {
        /// The subscription.
        msg_id: u16,
        /// The struct's bytes.
        data: &'a [u8],
    },
    /// A logged text (plain or tagged).
    Logging {
        /// The log level (`'0'`…`'7'` as PX4 writes it).
        level: u8,
        /// µs since boot.
        timestamp: u64,
        /// The text.
        text: &'a str,
    },
    /// The logger lost data for `duration_ms`.
    Dropout {
        /// Length of the gap, ms.
        duration_ms: u16,
    },
    /// A sync message.
    Sync,
    /// A message type this reader passes over.
    Other(u8),
}

/// Reads a ULog file message by message (module docs).
pub struct UlogReader<R: Read> {
    path: String,
    input: R,
    /// Start of the log, µs since boot (the header's timestamp).
    start: u64,
    offset: u64,
    buffer: Vec<u8>,
    truncated_at: Option<u64>,
    /// The offset of the message last returned.
    message_offset: u64,
}

impl UlogReader<BufReader<std::fs::File>> {
    /// Open the file at `path` and read its header.
    pub fn open(path: &str) -> Result<Self, UlogError> {
        let file =
            std::fs::File::open(path).map_err(|e| UlogError::Io { path: path.into(), message: e.to_string() })?;
        UlogReader::new(path, BufReader::new(file))
    }
}

/// Whether `bytes` start as a ULog file.
pub fn has_magic(bytes: &[u8]) -> bool {
    bytes.starts_with(&MAGIC)
}

/// Read as much of `n` bytes as there are: the count read (short only at the end).
fn read_up_to(input: &mut impl Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut filled = 0;
    while filled < buf.len() {
        match input.read(&mut buf[filled..]) {
            Ok(0) => break,
            Ok(k) => filled += k,
            Err(e) if e.kind() == ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(filled)
}

impl<R: Read> UlogReader<R> {
    /// Read the header from `input`; `path` names it in messages.
    pub fn new(path: &str, mut input: R) -> Result<Self, UlogError> {
        let mut header = [0u8; 16];
        let n = read_up_to(&mut input, &mut header)
            .map_err(|e| UlogError::Io { path: path.into(), message: e.to_string() })?;
        if n < 16 || !has_magic(&header) {
            let found = header[..n.min(8)].iter().map(|b| format!("{b:02x}")).collect::<Vec<_>>().join(" ");
            let found = if n == 0 { "an empty file".to_string() } else { found };
            return Err(UlogError::NotUlog { path: path.into(), found });
        }
        if header[7] != VERSION {
            return Err(UlogError::Malformed {
                path: path.into(),
                offset: 7,
                message: format!("ULog file format version {}, expected {VERSION}", header[7]),
            });
        }
        let mut ts = [0u8; 8];
        ts.copy_from_slice(&header[8..16]);
        Ok(UlogReader {
            path: path.into(),
            input,
            start: u64::from_le_bytes(ts),
            offset: 16,
            buffer: Vec::with_capacity(1024),
            truncated_at: None,
            message_offset: 16,
        })
    }

    /// The log's start, µs since boot (the header's timestamp; pyulog's
    /// `start_timestamp`).
    pub fn start_timestamp(&self) -> u64 {
        self.start
    }

    /// Where the file was cut short: the byte offset of its incomplete last message
    /// (`None` for a complete file).
    pub fn truncated_at(&self) -> Option<u64> {
        self.truncated_at
    }

    /// The byte offset of the message last returned.
    pub fn message_offset(&self) -> u64 {
        self.message_offset
    }

    fn malformed(&self, message: String) -> UlogError {
        UlogError::Malformed { path: self.path.clone(), offset: self.message_offset, message }
    }

    /// The next message; `None` at the end of the file or of its last complete message.
    pub fn next_message(&mut self) -> Result<Option<Message<'_>>, UlogError> {
        let io = |e: std::io::Error, path: &str| UlogError::Io { path: path.into(), message: e.to_string() };
        let mut head = [0u8; 3];
        let n = read_up_to(&mut self.input, &mut head).map_err(|e| io(e, &self.path))?;
        self.message_offset = self.offset;
        if n == 0 {
            return Ok(None);
        }
        if n < 3 {
            self.truncated_at = Some(self.offset);
            return Ok(None);
        }
        let size = u16::from_le_bytes([head[0], head[1]]) as usize;
        let kind = head[2];
        self.buffer.resize(size, 0);
        let got = read_up_to(&mut self.input, &mut self.buffer).map_err(|e| io(e, &self.path))?;
        if got < size {
            self.truncated_at = Some(self.offset);
            return Ok(None);
        }
        self.offset += 3 + size as u64;
        let b = &self.buffer[..];
        let text = |bytes: &'_ [u8]| -> Result<String, String> {
            std::str::from_utf8(bytes).map(str::to_string).map_err(|_| "a text that is not UTF-8".to_string())
        };
        let short = |what: &str| format!("a `{}` message too short for its {what}", kind as char);
        Ok(Some(match kind {
            b'B' => {
                if b.len() < 40 {
                    return Err(self.malformed(short("flags")));
                }
                // incompat_flags[0] bit 0: data appended at the offsets given (read as
                // the rest of the file); any other incompatible flag is unknown to us.
                let unknown = b[8] & !1 != 0 || b[9..16].iter().any(|&x| x != 0);
                if unknown {
                    return Err(self.malformed(format!(
                        "incompatible flags {:02x?} this reader does not know (a newer ULog variant)",
                        &b[8..16]
                    )));
                }
                Message::Other(b'B')
            }
            b'F' => {
                let t = text(b).map_err(|m| self.malformed(m))?;
                Message::Format(Format::parse(&t).map_err(|m| self.malformed(m))?)
            }
            b'I' | b'P' => {
                let Some(&len) = b.first() else { return Err(self.malformed(short("key"))) };
                let key = b.get(1..1 + len as usize).ok_or_else(|| self.malformed(short("key")))?;
                let key = std::str::from_utf8(key).map_err(|_| self.malformed("a key that is not UTF-8".into()))?;
                let value = &b[1 + len as usize..];
                if kind == b'I' {
                    Message::Info { key, value }
                } else {
                    let (ty, name) = key.split_once(' ').unwrap_or(("", key));
                    let v = match (ty, value.len()) {
                        ("int32_t", 4) => Basic::I32.read(value),
                        ("float", 4) => Basic::F32.read(value),
                        _ => {
                            return Err(self.malformed(format!("parameter `{key}`: expected an int32_t or float value")))
                        }
                    };
                    Message::Parameter { name, value: v }
                }
            }
            b'A' => {
                if b.len() < 3 {
                    return Err(self.malformed(short("ids")));
                }
                let topic = std::str::from_utf8(&b[3..])
                    .map_err(|_| self.malformed("a topic name that is not UTF-8".into()))?;
                Message::AddLogged { multi_id: b[0], msg_id: u16::from_le_bytes([b[1], b[2]]), topic }
            }
            b'D' => {
                if b.len() < 2 {
                    return Err(self.malformed(short("id")));
                }
                Message::Data { msg_id: u16::from_le_bytes([b[0], b[1]]), data: &b[2..] }
            }
            b'L' | b'C' => {
                let skip = if kind == b'C' { 3 } else { 1 };
                if b.len() < skip + 8 {
                    return Err(self.malformed(short("time")));
                }
                let mut ts = [0u8; 8];
                ts.copy_from_slice(&b[skip..skip + 8]);
                Message::Logging {
                    level: b[0],
                    timestamp: u64::from_le_bytes(ts),
                    text: std::str::from_utf8(&b[skip + 8..]).unwrap_or("(not UTF-8)"),
                }
            }
            b'O' => {
                if b.len() < 2 {
                    return Err(self.malformed(short("duration")));
                }
                Message::Dropout { duration_ms: u16::from_le_bytes([b[0], b[1]]) }
            }
            b'S' => {
                if b.get(..8) != Some(&SYNC_MAGIC[..]) {
                    return Err(self.malformed("a sync message without the sync magic".into()));
                }
                Message::Sync
            }
            other => Message::Other(other),
        }))
    }
}

/// Writes a ULog file: header and flag bits at [`UlogWriter::new`], then definitions
/// (formats, information, parameters, subscriptions) and data in the order called.
/// PX4 writes every format before the first subscription; so should a caller.
pub struct UlogWriter<W: Write> {
    out: W,
}

impl<W: Write> UlogWriter<W> {
    /// Start a log whose start time is `start_timestamp` µs since boot.
    pub fn new(mut out: W, start_timestamp: u64) -> std::io::Result<Self> {
        out.write_all(&MAGIC)?;
        out.write_all(&[VERSION])?;
        out.write_all(&start_timestamp.to_le_bytes())?;
        let mut w = UlogWriter { out };
        w.message(b'B', &[0u8; 40])?;
        Ok(w)
    }

    fn message(&mut self, kind: u8, payload: &[u8]) -> std::io::Result<()> {
        let size = u16::try_from(payload.len())
            .map_err(|_| std::io::Error::new(ErrorKind::InvalidInput, "a ULog message over 65535 bytes"))?;
        self.out.write_all(&size.to_le_bytes())?;
        self.out.write_all(&[kind])?;
        self.out.write_all(payload)
    }

    fn keyed(&mut self, kind: u8, key: &str, value: &[u8]) -> std::io::Result<()> {
        let len = u8::try_from(key.len())
            .map_err(|_| std::io::Error::new(ErrorKind::InvalidInput, "a ULog key over 255 bytes"))?;
        let mut p = Vec::with_capacity(1 + key.len() + value.len());
        p.push(len);
        p.extend_from_slice(key.as_bytes());
        p.extend_from_slice(value);
        self.message(kind, &p)
    }

    /// A format definition.
    pub fn format(&mut self, format: &Format) -> std::io::Result<()> {
        self.message(b'F', format.to_text().as_bytes())
    }

    /// A text information message (`char[len] key`).
    pub fn info_text(&mut self, key: &str, value: &str) -> std::io::Result<()> {
        self.keyed(b'I', &format!("char[{}] {key}", value.len()), value.as_bytes())
    }

    /// A `float` parameter.
    pub fn parameter_float(&mut self, name: &str, value: f32) -> std::io::Result<()> {
        self.keyed(b'P', &format!("float {name}"), &value.to_le_bytes())
    }

    /// An `int32_t` parameter.
    pub fn parameter_int(&mut self, name: &str, value: i32) -> std::io::Result<()> {
        self.keyed(b'P', &format!("int32_t {name}"), &value.to_le_bytes())
    }

    /// Subscribe instance `multi_id` of `topic` under `msg_id`.
    pub fn add_logged(&mut self, multi_id: u8, msg_id: u16, topic: &str) -> std::io::Result<()> {
        let mut p = vec![multi_id];
        p.extend_from_slice(&msg_id.to_le_bytes());
        p.extend_from_slice(topic.as_bytes());
        self.message(b'A', &p)
    }

    /// A data message of subscription `msg_id` (`data`: the packed struct).
    pub fn data(&mut self, msg_id: u16, data: &[u8]) -> std::io::Result<()> {
        let mut p = Vec::with_capacity(2 + data.len());
        p.extend_from_slice(&msg_id.to_le_bytes());
        p.extend_from_slice(data);
        self.message(b'D', &p)
    }

    /// A logged text at `level` (`b'6'`: info).
    pub fn logging(&mut self, level: u8, timestamp: u64, text: &str) -> std::io::Result<()> {
        let mut p = vec![level];
        p.extend_from_slice(&timestamp.to_le_bytes());
        p.extend_from_slice(text.as_bytes());
        self.message(b'L', &p)
    }

    /// A sync message.
    pub fn sync(&mut self) -> std::io::Result<()> {
        self.message(b'S', &SYNC_MAGIC)
    }

    /// A dropout of `duration_ms`.
    pub fn dropout(&mut self, duration_ms: u16) -> std::io::Result<()> {
        self.message(b'O', &duration_ms.to_le_bytes())
    }

    /// Flush and hand back the output.
    pub fn finish(mut self) -> std::io::Result<W> {
        self.out.flush()?;
        Ok(self.out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A hand-assembled file (bytes written here, not by [`UlogWriter`]) read back.
    #[test]
    fn reads_a_hand_made_file() {
        let mut f = MAGIC.to_vec();
        f.push(1);
        f.extend_from_slice(&5_000_000u64.to_le_bytes());
        let mut msg = |kind: u8, p: &[u8]| {
            f.extend_from_slice(&(p.len() as u16).to_le_bytes());
            f.push(kind);
            f.extend_from_slice(p);
        };
        msg(b'F', b"inner:float a;uint8_t[3] _padding0;");
        msg(b'F', b"t:uint64_t timestamp;inner[2] v;int16_t k;");
        let mut p = vec![9u8];
        p.extend_from_slice(b"float ABC");
        p.extend_from_slice(&2.5f32.to_le_bytes());
        msg(b'P', &p);
        msg(b'A', &[0, 7, 0, b't']);
        let mut d = vec![7u8, 0];
        d.extend_from_slice(&6_000_000u64.to_le_bytes());
        d.extend_from_slice(&1.5f32.to_le_bytes());
        d.extend_from_slice(&[0, 0, 0]);
        d.extend_from_slice(&(-3.0f32).to_le_bytes());
        d.extend_from_slice(&[0, 0, 0]);
        d.extend_from_slice(&(-2i16).to_le_bytes());
        msg(b'D', &d);
        msg(b'O', &[44, 1]);
        let mut r = UlogReader::new("x.ulg", &f[..]).unwrap();
        assert_eq!(r.start_timestamp(), 5_000_000);
        let mut formats = HashMap::new();
        let mut seen = Vec::new();
        while let Some(m) = r.next_message().unwrap() {
            match m {
                Message::Format(fm) => {
                    formats.insert(fm.name.clone(), fm);
                }
                Message::Parameter { name, value } => seen.push(format!("{name}={value}")),
                Message::AddLogged { multi_id, msg_id, topic } => seen.push(format!("{topic}/{multi_id}@{msg_id}")),
                Message::Data { msg_id, data } => {
                    let l = Layout::of(&formats, "t").unwrap();
                    assert_eq!(l.size(), 8 + 2 * 7 + 2);
                    assert_eq!(l.slot("v[1].a").unwrap().get(data, 0), Some(-3.0));
                    assert_eq!(l.slot("v[0].a").unwrap().get(data, 0), Some(1.5));
                    assert_eq!(l.slot("k").unwrap().get(data, 0), Some(-2.0));
                    assert_eq!(l.slot("timestamp").unwrap().get(data, 0), Some(6e6));
                    seen.push(format!("D{msg_id}"));
                }
                Message::Dropout { duration_ms } => seen.push(format!("O{duration_ms}")),
                other => panic!("{other:?}"),
            }
        }
        assert_eq!(seen, ["ABC=2.5", "t/0@7", "D7", "O300"]);
        assert_eq!(r.truncated_at(), None);
        // Cut inside the last message: read up to the one before, and say where.
        let cut = &f[..f.len() - 1];
        let mut r = UlogReader::new("x.ulg", cut).unwrap();
        let mut count = 0;
        while r.next_message().unwrap().is_some() {
            count += 1;
        }
        assert_eq!(count, 5);
        assert_eq!(r.truncated_at(), Some((f.len() - 5) as u64));
    }

    #[test]
    fn a_file_that_is_not_ulog_is_named_so() {
        let e = UlogReader::new("a.csv", &b"t,wx,wy\n0,1,2\n"[..]).err().unwrap();
        assert_eq!(
            e.to_string(),
            "a.csv: not a ULog file: expected the bytes `ULog` 01 12 35 at the start, found 74 2c 77 78 2c 77 79 0a"
        );
        let e = UlogReader::new("e.ulg", &b""[..]).err().unwrap();
        assert!(e.to_string().ends_with("found an empty file"), "{e}");
        let mut v2 = MAGIC.to_vec();
        v2.push(2);
        v2.extend_from_slice(&[0; 8]);
        let e = UlogReader::new("v.ulg", &v2[..]).err().unwrap();
        assert!(e.to_string().contains("version 2, expected 1"), "{e}");
    }

    #[test]
    fn the_writer_writes_what_the_reader_reads() {
        let mut w = UlogWriter::new(Vec::new(), 42).unwrap();
        let fm = Format::parse("x:uint64_t timestamp;float[3] xyz;").unwrap();
        w.format(&fm).unwrap();
        w.info_text("sys_name", "rotor-ftc").unwrap();
        w.parameter_int("CA_ROTOR_COUNT", 6).unwrap();
        w.parameter_float("THR_MDL_FAC", 0.25).unwrap();
        w.add_logged(1, 3, "x").unwrap();
        w.data(3, &[1, 2]).unwrap();
        w.logging(b'6', 99, "hello").unwrap();
        w.sync().unwrap();
        w.dropout(12).unwrap();
        let bytes = w.finish().unwrap();
        let mut r = UlogReader::new("w.ulg", &bytes[..]).unwrap();
        assert_eq!(r.start_timestamp(), 42);
        let mut got = Vec::new();
        while let Some(m) = r.next_message().unwrap() {
            got.push(format!("{m:?}"));
        }
        assert_eq!(got[0], "Other(66)");
        assert_eq!(got[1], format!("{:?}", Message::Format(fm)));
        assert!(got[2].contains("char[9] sys_name"));
        assert_eq!(got[3], "Parameter { name: \"CA_ROTOR_COUNT\", value: 6.0 }");
        assert_eq!(got[4], "Parameter { name: \"THR_MDL_FAC\", value: 0.25 }");
        assert_eq!(got[5], "AddLogged { multi_id: 1, msg_id: 3, topic: \"x\" }");
        assert_eq!(got[6], "Data { msg_id: 3, data: [1, 2] }");
        assert_eq!(got[7], "Logging { level: 54, timestamp: 99, text: \"hello\" }");
        assert_eq!(got[8..], ["Sync".to_string(), "Dropout { duration_ms: 12 }".to_string()]);
    }
}
