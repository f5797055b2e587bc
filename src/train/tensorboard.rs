//! A minimal TensorBoard event-file writer (scalars only): TFRecord framing with masked
//! CRC-32C around hand-encoded `tensorflow.Event` protobufs, readable by TensorBoard and
//! `tensorboard.backend.event_processing`.

use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// TFRecord's CRC mask: rotate right by 15 and add a constant.
pub fn masked_crc32c(data: &[u8]) -> u32 {
    let crc = crc32c::crc32c(data);
    crc.rotate_right(15).wrapping_add(0xa282_ead8)
}

fn varint(mut v: u64, out: &mut Vec<u8>) {
    while v >= 0x80 {
        out.push((v as u8) | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

fn key(field: u32, wire_type: u32, out: &mut Vec<u8>) {
    varint(u64::from((field << 3) | wire_type), out);
}

fn length_delimited(field: u32, bytes: &[u8], out: &mut Vec<u8>) {
    key(field, 2, out);
    varint(bytes.len() as u64, out);
    out.extend_from_slice(bytes);
}

/// `Event { wall_time = 1 (double), step = 2 (int64), file_version = 3 | summary = 5 }`.
fn event(wall_time_s: f64, step: i64, body: impl FnOnce(&mut Vec<u8>)) -> Vec<u8> {
    let mut e = Vec::with_capacity(64);
    key(1, 1, &mut e);
    e.extend_from_slice(&wall_time_s.to_le_bytes());
    key(2, 0, &mut e);
    varint(step as u64, &mut e);
    body(&mut e);
    e
}

/// `Summary { value = 1: Value { tag = 1 (string), simple_value = 2 (float) } }`.
fn scalar_summary(tag: &str, value: f32) -> Vec<u8> {
    let mut v = Vec::with_capacity(tag.len() + 8);
    length_delimited(1, tag.as_bytes(), &mut v);
    key(2, 5, &mut v);
    v.extend_from_slice(&value.to_le_bytes());
    let mut s = Vec::with_capacity(v.len() + 2);
    length_delimited(1, &v, &mut s);
    s
}

/// Appends scalar events to `events.out.tfevents.*` in a run directory.
pub struct EventWriter {
    path: PathBuf,
    file: BufWriter<File>,
}

impl EventWriter {
    /// Creates (or, on resume, appends to) the event file in `dir`.
    pub fn open(dir: &Path, resume: bool) -> std::io::Result<Self> {
        let path = dir.join(super::run_dir::EVENTS_FILE);
        let existed = path.exists();
        let file = OpenOptions::new()
            .create(true)
            .append(true)
            .truncate(false)
            .open(&path)?;
        let mut writer = Self {
            path,
            file: BufWriter::new(file),
        };
        if !(resume && existed) {
            let header = event(now_s(), 0, |e| length_delimited(3, b"brain.Event:2", e));
            writer.record(&header)?;
        }
        Ok(writer)
    }

    /// The event file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn record(&mut self, data: &[u8]) -> std::io::Result<()> {
        let len = (data.len() as u64).to_le_bytes();
        self.file.write_all(&len)?;
        self.file.write_all(&masked_crc32c(&len).to_le_bytes())?;
        self.file.write_all(data)?;
        self.file.write_all(&masked_crc32c(data).to_le_bytes())
    }

    /// One scalar at `step`.
    pub fn scalar(&mut self, tag: &str, value: f32, step: u64) -> std::io::Result<()> {
        let summary = scalar_summary(tag, value);
        let e = event(now_s(), step as i64, |e| length_delimited(5, &summary, e));
        self.record(&e)
    }

    /// Flushes to disk.
    pub fn flush(&mut self) -> std::io::Result<()> {
        self.file.flush()
    }
}

fn now_s() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

/// Reads back the scalars of an event file: (tag, step, value), checking every CRC.
pub fn read_scalars(path: &Path) -> Result<Vec<(String, u64, f32)>, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut out = Vec::new();
    let mut at = 0;
    let take = |at: &mut usize, n: usize| -> Result<&[u8], String> {
        let s = bytes.get(*at..*at + n).ok_or("truncated record")?;
        *at += n;
        Ok(s)
    };
    while at < bytes.len() {
        let len_bytes = take(&mut at, 8)?;
        let len = u64::from_le_bytes(len_bytes.try_into().expect("8 bytes")) as usize;
        let len_crc = u32::from_le_bytes(take(&mut at, 4)?.try_into().expect("4 bytes"));
        if len_crc != masked_crc32c(len_bytes) {
            return Err("length CRC mismatch".into());
        }
        let data = take(&mut at, len)?;
        let data_crc = u32::from_le_bytes(take(&mut at, 4)?.try_into().expect("4 bytes"));
        if data_crc != masked_crc32c(data) {
            return Err("data CRC mismatch".into());
        }
        if let Some(s) = parse_scalar_event(data) {
            out.push(s);
        }
    }
    Ok(out)
}

fn read_varint(data: &[u8], at: &mut usize) -> Option<u64> {
    let mut v = 0u64;
    for shift in (0..64).step_by(7) {
        let b = *data.get(*at)?;
        *at += 1;
        v |= u64::from(b & 0x7f) << shift;
        if b < 0x80 {
            return Some(v);
        }
    }
    None
}

/// Walks a protobuf message, calling `f(field, wire_type, payload)` for fixed/length fields and
/// `f(field, 0, varint bytes)` for varints.
fn fields<'a>(data: &'a [u8], mut f: impl FnMut(u32, u32, &'a [u8], u64)) -> Option<()> {
    let mut at = 0;
    while at < data.len() {
        let k = read_varint(data, &mut at)?;
        let (field, wire) = ((k >> 3) as u32, (k & 7) as u32);
        match wire {
            0 => {
                let v = read_varint(data, &mut at)?;
                f(field, 0, &[], v);
            }
            1 => {
                f(field, 1, data.get(at..at + 8)?, 0);
                at += 8;
            }
            2 => {
                let n = read_varint(data, &mut at)? as usize;
                f(field, 2, data.get(at..at + n)?, 0);
                at += n;
            }
            5 => {
                f(field, 5, data.get(at..at + 4)?, 0);
                at += 4;
            }
            _ => return None,
        }
    }
    Some(())
}

fn parse_scalar_event(data: &[u8]) -> Option<(String, u64, f32)> {
    let (mut step, mut summary) = (0u64, None);
    fields(data, |field, wire, payload, v| match (field, wire) {
        (2, 0) => step = v,
        (5, 2) => summary = Some(payload),
        _ => {}
    })?;
    let mut value_msg = None;
    fields(summary?, |field, wire, payload, _| {
        if (field, wire) == (1, 2) {
            value_msg = Some(payload);
        }
    })?;
    let (mut tag, mut value) = (None, None);
    fields(value_msg?, |field, wire, payload, _| match (field, wire) {
        (1, 2) => tag = Some(String::from_utf8_lossy(payload).into_owned()),
        (2, 5) => value = Some(f32::from_le_bytes(payload.try_into().expect("4 bytes"))),
        _ => {}
    })?;
    Some((tag?, step, value?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    // The mask is written out as TFRecord's spec states it, not as the code under test does.
    #[allow(clippy::manual_rotate)]
    fn crc32c_matches_the_standard_check_value() {
        // The CRC-32C (Castagnoli) check value of "123456789" is 0xE3069283 (RFC 3720 B.4).
        assert_eq!(crc32c::crc32c(b"123456789"), 0xE306_9283);
        let crc: u32 = 0xE306_9283;
        assert_eq!(
            masked_crc32c(b"123456789"),
            ((crc >> 15) | (crc << 17)).wrapping_add(0xa282_ead8)
        );
    }

    #[test]
    fn varints_encode_as_protobuf_does() {
        // Protobuf docs: 150 encodes as 96 01; 300 as ac 02.
        let mut out = Vec::new();
        varint(150, &mut out);
        assert_eq!(out, [0x96, 0x01]);
        out.clear();
        varint(300, &mut out);
        assert_eq!(out, [0xac, 0x02]);
    }

    #[test]
    fn scalars_round_trip_through_the_event_file() {
        let dir = std::env::temp_dir().join(format!("tb-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut w = EventWriter::open(&dir, false).unwrap();
        w.scalar("loss/v", 0.25, 10).unwrap();
        w.scalar("rate/success", -1.5e-3, 4_000_000_000).unwrap();
        w.flush().unwrap();
        let got = read_scalars(w.path()).unwrap();
        assert_eq!(
            got,
            vec![
                ("loss/v".to_string(), 10, 0.25),
                ("rate/success".to_string(), 4_000_000_000, -1.5e-3)
            ]
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
