//! A watch over the records inside uncompressed chunks, which the mcap crate (0.26) frames
//! without checking that each fits in its chunk: a record that claims more bytes than its
//! chunk has left makes it subtract with overflow, a panic in builds with overflow checks
//! (release builds wrap and read the records after the chunk as the chunk's; found by
//! `fuzz/`). [`ChunkFraming`] sees every byte before the linear reader does, follows the
//! top-level records and the records of each uncompressed chunk, and names the offset of the
//! first record that overruns its chunk: the reader is given no byte from there on, so it
//! stops before it could read that record.
//!
//! Everything else about the records (their kinds, their contents, compressed chunks, CRCs)
//! is left to the linear reader; what this watch cannot follow (a chunk whose own fields do
//! not fit in it) it skips, for the reader to reject.

use mcap::MAGIC;
use mcap::records::op;

/// An opcode and a length, the start of every record.
const RECORD_HEADER: usize = 1 + 8;
/// A chunk's fixed fields: message start and end time, uncompressed size and CRC, and the
/// length of its compression's name.
const CHUNK_FIXED: usize = 8 + 8 + 8 + 4 + 4;
/// The longest compression name followed; MCAP's are `""`, `"zstd"` and `"lz4"`.
const COMPRESSION_NAME_LIMIT: usize = 64;

/// What the next bytes are.
#[derive(Clone, Copy, Debug)]
enum Expect {
    /// The opening magic.
    Magic,
    /// A top-level record's header.
    Record,
    /// A chunk's fixed fields; the chunk record ends at `end`.
    ChunkFixed { end: u64 },
    /// A chunk's compression name of `len` bytes.
    Compression { end: u64, len: usize },
    /// The length of a chunk's records, which are uncompressed when `plain`.
    RecordsLength { end: u64, plain: bool },
    /// The header of a record inside an uncompressed chunk, whose records end at `records`.
    Inner { end: u64, records: u64 },
}

/// Follows a recording's bytes in order (see the module docs).
#[derive(Debug)]
pub(super) struct ChunkFraming {
    expect: Expect,
    /// Bytes seen.
    offset: u64,
    /// Bytes to pass over before the next field.
    skip: u64,
    /// The field being collected.
    field: Vec<u8>,
    /// Where the first overrunning record starts, and what is wrong with it.
    overrun: Option<(u64, String)>,
}

impl Default for ChunkFraming {
    fn default() -> Self {
        Self {
            expect: Expect::Magic,
            offset: 0,
            skip: 0,
            field: Vec::new(),
            overrun: None,
        }
    }
}

impl ChunkFraming {
    /// The offset before which the bytes are well framed, and why the byte there is not;
    /// `None` while every record seen fits.
    pub(super) fn overrun(&self) -> Option<(u64, &str)> {
        self.overrun.as_ref().map(|(at, why)| (*at, why.as_str()))
    }

    /// Follows the next `bytes` of the recording.
    pub(super) fn feed(&mut self, mut bytes: &[u8]) {
        while !bytes.is_empty() && self.overrun.is_none() {
            if self.skip > 0 {
                let n = self.skip.min(bytes.len() as u64);
                self.skip -= n;
                self.offset += n;
                bytes = &bytes[n as usize..];
                continue;
            }
            let need = self.need() - self.field.len();
            let n = need.min(bytes.len());
            self.field.extend_from_slice(&bytes[..n]);
            self.offset += n as u64;
            bytes = &bytes[n..];
            if n == need {
                self.step();
                self.field.clear();
            }
        }
    }

    /// The length of the field expected next.
    fn need(&self) -> usize {
        match self.expect {
            Expect::Magic => MAGIC.len(),
            Expect::Record | Expect::Inner { .. } => RECORD_HEADER,
            Expect::ChunkFixed { .. } => CHUNK_FIXED,
            Expect::Compression { len, .. } => len,
            Expect::RecordsLength { .. } => 8,
        }
    }

    /// Takes the collected field; `self.offset` is just after it.
    fn step(&mut self) {
        let f = &self.field;
        let start = self.offset - f.len() as u64;
        self.expect = match self.expect {
            Expect::Magic => Expect::Record,
            Expect::Record => {
                let len = u64_at(f, 1);
                if f[0] == op::CHUNK && len >= CHUNK_FIXED as u64 {
                    Expect::ChunkFixed {
                        end: self.offset.saturating_add(len),
                    }
                } else {
                    self.skip = len;
                    Expect::Record
                }
            }
            Expect::ChunkFixed { end } => {
                let len = u32::from_le_bytes(f[28..32].try_into().expect("4 bytes")) as usize;
                self.within(end, len as u64, len <= COMPRESSION_NAME_LIMIT, |end| {
                    Expect::Compression { end, len }
                })
            }
            Expect::Compression { end, .. } => {
                let plain = f.is_empty();
                self.within(end, 8, true, |end| Expect::RecordsLength { end, plain })
            }
            Expect::RecordsLength { end, plain } => {
                let len = u64_at(f, 0);
                let records = self.offset.saturating_add(len);
                self.within(end, len, plain, |end| Expect::Inner { end, records })
            }
            Expect::Inner { end, records } => {
                let claimed = (RECORD_HEADER as u64).saturating_add(u64_at(f, 1));
                if claimed > records - start {
                    self.overrun = Some((
                        start,
                        format!(
                            "a record of {claimed} bytes in an uncompressed chunk that has {} left",
                            records - start
                        ),
                    ));
                } else {
                    self.skip = claimed - RECORD_HEADER as u64;
                }
                Expect::Inner { end, records }
            }
        };
        if let Expect::Inner { end, records } = self.expect {
            self.end_of_records(end, records);
        }
    }

    /// The next state when `len` more bytes of the chunk ending at `end` fit in it and the
    /// chunk is worth following (`follow`); otherwise the rest of the chunk is skipped.
    fn within(
        &mut self,
        end: u64,
        len: u64,
        follow: bool,
        next: impl FnOnce(u64) -> Expect,
    ) -> Expect {
        if follow && self.offset.saturating_add(len) <= end {
            next(end)
        } else {
            self.skip = end.saturating_sub(self.offset);
            Expect::Record
        }
    }

    /// At the end of an uncompressed chunk's records, skips what follows them in the chunk;
    /// when fewer bytes than a record header are left of them, that is an overrun.
    fn end_of_records(&mut self, end: u64, records: u64) {
        if self.overrun.is_some() {
            return;
        }
        let next = self.offset.saturating_add(self.skip);
        if next >= records {
            self.skip = end.saturating_sub(self.offset);
            self.expect = Expect::Record;
        } else if records - next < RECORD_HEADER as u64 {
            self.overrun = Some((
                next,
                format!(
                    "{} bytes at the end of an uncompressed chunk's records, too few for a record",
                    records - next
                ),
            ));
        }
    }
}

fn u64_at(bytes: &[u8], at: usize) -> u64 {
    u64::from_le_bytes(bytes[at..at + 8].try_into().expect("8 bytes"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(opcode: u8, body: &[u8]) -> Vec<u8> {
        let mut out = vec![opcode];
        out.extend_from_slice(&(body.len() as u64).to_le_bytes());
        out.extend_from_slice(body);
        out
    }

    /// A chunk record of `compression` holding `records` (taken as they are).
    fn chunk(compression: &str, records: &[u8]) -> Vec<u8> {
        let mut body = vec![0u8; 8 + 8 + 8 + 4];
        body.extend_from_slice(&(compression.len() as u32).to_le_bytes());
        body.extend_from_slice(compression.as_bytes());
        body.extend_from_slice(&(records.len() as u64).to_le_bytes());
        body.extend_from_slice(records);
        record(op::CHUNK, &body)
    }

    /// A file: magic, a header, `chunks`, a data end, then returns the offset of the first
    /// chunk's records.
    fn file(chunks: &[Vec<u8>]) -> (Vec<u8>, u64) {
        let mut out = MAGIC.to_vec();
        out.extend(record(op::HEADER, &[0; 8]));
        let first = out.len() as u64 + 9 + 32 + 8;
        for c in chunks {
            out.extend_from_slice(c);
        }
        out.extend(record(op::DATA_END, &[0; 4]));
        out.extend_from_slice(MAGIC);
        (out, first)
    }

    fn overrun_of(bytes: &[u8], piece: usize) -> Option<u64> {
        let mut framing = ChunkFraming::default();
        for part in bytes.chunks(piece) {
            framing.feed(part);
        }
        framing.overrun().map(|(at, _)| at)
    }

    #[test]
    fn records_that_fit_their_chunks_pass() {
        let plain = [record(op::MESSAGE, &[7; 30]), record(op::MESSAGE, &[])].concat();
        let (bytes, _) = file(&[
            chunk("", &plain),
            chunk("zstd", &[0xFF; 40]),
            chunk("", &[]),
        ]);
        for piece in [1, 5, 9, bytes.len()] {
            assert_eq!(overrun_of(&bytes, piece), None, "in pieces of {piece}");
        }
    }

    #[test]
    fn a_record_longer_than_its_chunk_is_found_at_its_start() {
        let mut long = record(op::MESSAGE, &[1; 10]);
        long[1..9].copy_from_slice(&100u64.to_le_bytes());
        let records = [record(op::MESSAGE, &[2; 4]), long].concat();
        let (bytes, first) = file(&[chunk("", &[2; 0]), chunk("", &records)]);
        let second = first + 9 + 32 + 8; // after the empty first chunk
        for piece in [1, 3, bytes.len()] {
            assert_eq!(
                overrun_of(&bytes, piece),
                Some(second + 13),
                "in pieces of {piece}"
            );
        }
    }

    #[test]
    fn a_record_header_cut_by_its_chunks_end_is_found() {
        let records = [record(op::MESSAGE, &[]), vec![op::MESSAGE, 0, 0]].concat();
        let (bytes, first) = file(&[chunk("", &records)]);
        assert_eq!(overrun_of(&bytes, 1), Some(first + 9));
        // Compressed records are the decompressor's to frame.
        let (bytes, _) = file(&[chunk("lz4", &records)]);
        assert_eq!(overrun_of(&bytes, 1), None);
    }
}
