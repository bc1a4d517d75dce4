//! The bit-level codes every entry body is written in: fixed-width fields,
//! exp-Golomb codes for unbounded non-negative numbers, zigzag for signed
//! ones, and LEB128 for the byte-aligned fields around the bodies.
//!
//! Bit order: the stream's bit `k` is bit `k % 8` (0 = least significant)
//! of byte `k / 8`, and a field's least significant bit is written first.
//! That is DEFLATE's order; it lets the writer keep a small accumulator and
//! emit whole bytes without any reversal.

use crate::Error;

/// Maps signed to unsigned so that small magnitudes of either sign get
/// small codes: 0, -1, 1, -2, 2 … → 0, 1, 2, 3, 4 …
#[inline]
pub fn zigzag(v: i32) -> u32 {
    ((v << 1) ^ (v >> 31)) as u32
}

/// The inverse of [`zigzag`].
#[inline]
pub fn unzigzag(z: u32) -> i32 {
    ((z >> 1) as i32) ^ -((z & 1) as i32)
}

/// Number of significant bits of `v` (0 for 0).
#[inline]
pub fn bit_length(v: u64) -> u32 {
    64 - v.leading_zeros()
}

/// Appends bits to a byte vector; [`BitWriter::finish`] pads the last
/// byte with zeros.
pub struct BitWriter<'a> {
    out: &'a mut Vec<u8>,
    /// Pending bits, least significant first; fewer than 8 between calls.
    acc: u64,
    pending: u32,
}

impl<'a> BitWriter<'a> {
    /// A writer appending to `out` (whatever `out` holds is kept).
    pub fn new(out: &'a mut Vec<u8>) -> Self {
        Self {
            out,
            acc: 0,
            pending: 0,
        }
    }

    /// Writes the low `count` bits of `v` (`count` ≤ 64; higher bits of
    /// `v` are ignored).
    pub fn bits(&mut self, v: u64, count: u32) {
        debug_assert!(count <= 64);
        if count > 32 {
            self.bits(v & 0xffff_ffff, 32);
            self.bits(v >> 32, count - 32);
            return;
        }
        let v = if count == 32 {
            v & 0xffff_ffff
        } else {
            v & ((1u64 << count) - 1)
        };
        // `pending` < 8 and `count` ≤ 32, so the sum fits the accumulator.
        self.acc |= v << self.pending;
        self.pending += count;
        while self.pending >= 8 {
            self.out.push(self.acc as u8);
            self.acc >>= 8;
            self.pending -= 8;
        }
    }

    pub fn bit(&mut self, b: bool) {
        self.bits(b as u64, 1);
    }

    /// Order-`k` exp-Golomb code of `v`: with `w = v + 2^k` of `n` bits,
    /// `n - 1 - k` zero bits, a one, then the low `n - 1` bits of `w`.
    /// It costs `2n - 1 - k` bits: `k + 1` for values below `2^k`, and two
    /// more per doubling above, so `k` is set near the bit length of the
    /// typical value.
    pub fn exp_golomb(&mut self, v: u32, k: u32) {
        debug_assert!(k < 32);
        let w = v as u64 + (1u64 << k);
        let n = bit_length(w);
        let zeros = n - 1 - k;
        self.bits(0, zeros);
        self.bits(1, 1);
        self.bits(w, n - 1);
    }

    /// Pads to a whole byte with zero bits.
    pub fn finish(self) {
        if self.pending > 0 {
            self.out.push(self.acc as u8);
        }
    }
}

/// Reads the codes [`BitWriter`] writes from a byte slice, failing (never
/// panicking) when the slice runs out or a code is malformed.
pub struct BitReader<'a> {
    data: &'a [u8],
    /// Next bit to read.
    pos: usize,
    /// Where `data` starts in the whole frame, for error offsets.
    origin: usize,
    /// What is being read, for error messages (e.g. "entry 3 (character
    /// 7)"); formatted only when there is an error.
    what: &'a dyn std::fmt::Display,
}

impl<'a> BitReader<'a> {
    /// A reader over `data`, which starts at byte `origin` of the frame.
    pub fn new(data: &'a [u8], origin: usize, what: &'a dyn std::fmt::Display) -> Self {
        Self {
            data,
            pos: 0,
            origin,
            what,
        }
    }

    /// An error at the current position.
    pub fn error(&self, reason: impl std::fmt::Display) -> Error {
        Error::Wire {
            at: self.origin + self.pos / 8,
            reason: format!("{}: {reason}", self.what),
        }
    }

    /// Reads `count` bits (≤ 64), least significant first.
    pub fn bits(&mut self, count: u32) -> Result<u64, Error> {
        debug_assert!(count <= 64);
        if self.data.len() * 8 - self.pos < count as usize {
            return Err(self.error(format!(
                "truncated: {count} more bits needed, {} left",
                self.data.len() * 8 - self.pos
            )));
        }
        let mut v = 0u64;
        let mut got = 0u32;
        while got < count {
            let byte = self.data[self.pos / 8] as u64;
            let off = (self.pos % 8) as u32;
            let take = (8 - off).min(count - got);
            v |= ((byte >> off) & ((1u64 << take) - 1)) << got;
            got += take;
            self.pos += take as usize;
        }
        Ok(v)
    }

    pub fn bit(&mut self) -> Result<bool, Error> {
        Ok(self.bits(1)? == 1)
    }

    /// Reads `count` ≤ 32 bits.
    pub fn bits_u32(&mut self, count: u32) -> Result<u32, Error> {
        debug_assert!(count <= 32);
        Ok(self.bits(count)? as u32)
    }

    /// Reads an order-`k` exp-Golomb code of a `u32`; a code for a larger
    /// value is an error, so a run of zero bits cannot make it read on.
    pub fn exp_golomb(&mut self, k: u32) -> Result<u32, Error> {
        let mut zeros = 0u32;
        while !self.bit()? {
            zeros += 1;
            if zeros + k > 32 {
                return Err(self.error("exp-Golomb code longer than any 32-bit value"));
            }
        }
        let low = self.bits(zeros + k)?;
        let w = (1u64 << (zeros + k)) | low;
        u32::try_from(w - (1u64 << k)).map_err(|_| self.error("exp-Golomb value exceeds 32 bits"))
    }

    /// Checks that only the zero padding of the last byte is left.
    pub fn finish(&self) -> Result<(), Error> {
        let left = self.data.len() * 8 - self.pos;
        if left >= 8 {
            return Err(self.error(format!("{} bytes left over after the body", left / 8)));
        }
        if left > 0 && self.data[self.pos / 8] >> (self.pos % 8) != 0 {
            return Err(self.error("padding bits are not zero"));
        }
        Ok(())
    }
}

/// Appends `v` as unsigned LEB128 (7 bits a byte, low first, high bit set
/// on every byte but the last).
pub fn write_leb(out: &mut Vec<u8>, mut v: u32) {
    loop {
        let byte = (v & 0x7f) as u8;
        v >>= 7;
        if v == 0 {
            out.push(byte);
            return;
        }
        out.push(byte | 0x80);
    }
}

/// How many bytes [`write_leb`] writes for `v`.
pub fn leb_len(v: u32) -> usize {
    (bit_length(v as u64).max(1) as usize).div_ceil(7)
}

/// Reads an unsigned LEB128 `u32` at `bytes[*pos..]`, advancing `pos`.
/// More than five bytes, or bits beyond 32, are an error. `origin` is the
/// frame offset of `bytes[0]`.
pub fn read_leb(bytes: &[u8], pos: &mut usize, origin: usize, what: &str) -> Result<u32, Error> {
    let start = *pos;
    let mut v = 0u32;
    for k in 0..5 {
        let Some(&byte) = bytes.get(*pos) else {
            return Err(Error::Wire {
                at: origin + *pos,
                reason: format!("{what}: truncated in a LEB128 number"),
            });
        };
        *pos += 1;
        let payload = (byte & 0x7f) as u32;
        if k == 4 && payload > 0x0f {
            break;
        }
        v |= payload << (7 * k);
        if byte & 0x80 == 0 {
            return Ok(v);
        }
    }
    Err(Error::Wire {
        at: origin + start,
        reason: format!("{what}: LEB128 number longer than 32 bits"),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zigzag_edges() {
        for (v, z) in [(0, 0), (-1, 1), (1, 2), (-2, 3), (2, 4)] {
            assert_eq!(zigzag(v), z);
            assert_eq!(unzigzag(z), v);
        }
        assert_eq!(zigzag(i32::MAX), u32::MAX - 1);
        assert_eq!(zigzag(i32::MIN), u32::MAX);
        for v in [i32::MIN, i32::MIN + 1, -65536, 65535, i32::MAX] {
            assert_eq!(unzigzag(zigzag(v)), v);
        }
    }

    #[test]
    fn fixed_fields_round_trip_in_lsb_first_order() {
        let mut buf = Vec::new();
        let mut w = BitWriter::new(&mut buf);
        w.bit(true);
        w.bits(0b10, 2);
        w.bits(0xabc, 12);
        w.bits(u64::MAX, 64);
        w.bits(0, 0);
        w.bits(0x1_2345_6789, 33);
        w.finish();
        // 1 + 2 + 12 + 64 + 33 = 112 bits = 14 bytes exactly.
        assert_eq!(buf.len(), 14);
        // First byte: bit0 = 1, bits 1-2 = 0b10, bits 3-7 = low 5 bits of 0xabc (0b11100).
        assert_eq!(buf[0], 0b1110_0101);
        let mut r = BitReader::new(&buf, 0, &"test");
        assert!(r.bit().unwrap());
        assert_eq!(r.bits(2).unwrap(), 0b10);
        assert_eq!(r.bits(12).unwrap(), 0xabc);
        assert_eq!(r.bits(64).unwrap(), u64::MAX);
        assert_eq!(r.bits(0).unwrap(), 0);
        assert_eq!(r.bits(33).unwrap(), 0x1_2345_6789);
        r.finish().unwrap();
        assert!(r.bit().is_err());
    }

    #[test]
    fn exp_golomb_round_trips_and_costs_what_it_says() {
        let values = [
            0u32,
            1,
            2,
            3,
            7,
            8,
            100,
            1000,
            65535,
            1 << 31,
            u32::MAX - 1,
            u32::MAX,
        ];
        for k in [0, 1, 3, 5, 8, 16, 31] {
            let mut buf = Vec::new();
            let mut w = BitWriter::new(&mut buf);
            for &v in &values {
                w.exp_golomb(v, k);
            }
            w.finish();
            let mut r = BitReader::new(&buf, 0, &"test");
            for &v in &values {
                assert_eq!(r.exp_golomb(k).unwrap(), v, "k {k}");
            }
            r.finish().unwrap();
        }
        // Cost: 2n - 1 - k bits for w = v + 2^k of n bits.
        let cost = |v: u32, k: u32| {
            let mut buf = Vec::new();
            let mut w = BitWriter::new(&mut buf);
            w.exp_golomb(v, k);
            w.bits(1, 1); // a marker to find the end
            w.finish();
            let total = buf.len() * 8 - buf.last().unwrap().leading_zeros() as usize;
            total - 1
        };
        assert_eq!(cost(0, 0), 1);
        assert_eq!(cost(1, 0), 3);
        assert_eq!(cost(0, 4), 5);
        assert_eq!(cost(100, 4), 9);
    }

    #[test]
    fn exp_golomb_rejects_runaway_and_oversized_codes() {
        // All zero bits: the prefix never ends within 32 bits.
        let zeros = [0u8; 16];
        let mut r = BitReader::new(&zeros, 10, &"test");
        let e = r.exp_golomb(0).unwrap_err();
        assert!(matches!(e, Error::Wire { at: 14, .. }), "{e}");
        // 32 zeros, a one and 32 ones: w = 2^33 - 1, v > u32::MAX.
        let mut buf = Vec::new();
        let mut w = BitWriter::new(&mut buf);
        w.bits(0, 32);
        w.bits(1, 1);
        w.bits(u64::MAX, 32);
        w.finish();
        let mut r = BitReader::new(&buf, 0, &"test");
        assert!(r.exp_golomb(0).is_err());
        // Truncated in the suffix: seven zeros, the one, then 7 bits missing.
        let mut r = BitReader::new(&[0b1000_0000], 0, &"test");
        assert!(r.exp_golomb(0).is_err());
    }

    #[test]
    fn finish_checks_padding_and_leftovers() {
        let mut r = BitReader::new(&[0b0000_0001], 0, &"test");
        r.bit().unwrap();
        r.finish().unwrap();
        let mut r = BitReader::new(&[0b0000_0011], 0, &"test");
        r.bit().unwrap();
        assert!(r.finish().is_err());
        let r = BitReader::new(&[0, 0], 0, &"test");
        assert!(r.finish().is_err());
    }

    #[test]
    fn leb128_edges() {
        for v in [0u32, 1, 127, 128, 16383, 16384, u32::MAX] {
            let mut buf = Vec::new();
            write_leb(&mut buf, v);
            assert_eq!(buf.len(), leb_len(v), "{v}");
            let mut pos = 0;
            assert_eq!(read_leb(&buf, &mut pos, 0, "test").unwrap(), v);
            assert_eq!(pos, buf.len());
        }
        assert_eq!(leb_len(127), 1);
        assert_eq!(leb_len(128), 2);
        assert_eq!(leb_len(u32::MAX), 5);
        // Truncated, too long, beyond 32 bits.
        let mut pos = 0;
        assert!(read_leb(&[0x80, 0x80], &mut pos, 0, "t").is_err());
        let mut pos = 0;
        assert!(read_leb(&[0x80; 6], &mut pos, 0, "t").is_err());
        let mut pos = 0;
        assert!(read_leb(&[0xff, 0xff, 0xff, 0xff, 0x1f], &mut pos, 0, "t").is_err());
        let mut pos = 0;
        assert_eq!(
            read_leb(&[0xff, 0xff, 0xff, 0xff, 0x0f], &mut pos, 0, "t").unwrap(),
            u32::MAX
        );
    }
}
