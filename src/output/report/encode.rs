//! Numbers for the page, packed compactly: a series is stored as little-endian IEEE floats in
//! base64 (32-bit for signal values, 64-bit for times), a constant series as one number, and
//! identical series (a demux output and its source, a sweep's shared time axis) only once. The
//! page decodes a series only when it is first plotted.

use std::collections::HashMap;

use serde::Serialize;

/// How a series is stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Precision {
    /// 32-bit floats (7 significant digits): signal values.
    Single,
    /// 64-bit floats: times, which must stay distinct over long runs with small steps.
    Double,
}

/// One stored series, as the page reads it.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Blob {
    /// `f` bits per float (32 or 64), `b` the base64 of the little-endian bytes.
    Packed {
        /// Bits per float.
        f: u8,
        /// Base64 text.
        b: String,
    },
    /// `n` times the finite value `c`.
    Constant {
        /// The value.
        c: f64,
        /// How many samples.
        n: usize,
    },
}

/// The series of a page, each stored once; a series is referred to by its index.
#[derive(Debug, Default)]
pub struct Blobs {
    list: Vec<Blob>,
    seen: HashMap<Vec<u8>, usize>,
}

impl Blobs {
    /// Stores `values` (unless an identical series is stored already) and returns its index.
    pub fn add(&mut self, values: &[f64], precision: Precision) -> usize {
        let constant = values
            .first()
            .filter(|c| c.is_finite() && values.iter().all(|v| v.to_bits() == c.to_bits()));
        let (key, blob) = match constant {
            Some(&c) => {
                let mut key = vec![0];
                key.extend(c.to_le_bytes());
                key.extend((values.len() as u64).to_le_bytes());
                (key, Blob::Constant { c, n: values.len() })
            }
            None => {
                let (tag, f, bytes) = match precision {
                    Precision::Single => (
                        1,
                        32,
                        values
                            .iter()
                            .flat_map(|v| (*v as f32).to_le_bytes())
                            .collect::<Vec<u8>>(),
                    ),
                    Precision::Double => {
                        (2, 64, values.iter().flat_map(|v| v.to_le_bytes()).collect())
                    }
                };
                let b = base64(&bytes);
                let mut key = bytes;
                key.push(tag);
                (key, Blob::Packed { f, b })
            }
        };
        let next = self.list.len();
        let index = *self.seen.entry(key).or_insert(next);
        if index == next {
            self.list.push(blob);
        }
        index
    }

    /// The stored series, in index order.
    pub fn into_list(self) -> Vec<Blob> {
        self.list
    }
}

/// Standard base64 (RFC 4648, with padding).
pub fn base64(bytes: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let n = chunk
            .iter()
            .enumerate()
            .fold(0u32, |n, (i, b)| n | u32::from(*b) << (16 - 8 * i));
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(char::from(ALPHABET[(n >> (18 - 6 * k) & 63) as usize]));
            } else {
                out.push('=');
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_rfc_4648_vectors() {
        let cases = [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ];
        for (text, expected) in cases {
            assert_eq!(base64(text.as_bytes()), expected);
        }
        assert_eq!(base64(&[0xff, 0xfe, 0xfd]), "//79");
    }

    #[test]
    fn identical_series_are_stored_once_and_constants_as_one_number() {
        let mut blobs = Blobs::default();
        let a = blobs.add(&[1.0, 2.0, 3.0], Precision::Single);
        let b = blobs.add(&[1.0, 2.0, 3.0], Precision::Single);
        let c = blobs.add(&[1.0, 2.0, 3.0], Precision::Double);
        let d = blobs.add(&[0.5; 4], Precision::Single);
        let e = blobs.add(&[0.5; 5], Precision::Single);
        assert_eq!((a, b, c, d, e), (0, 0, 1, 2, 3));
        let list = blobs.into_list();
        assert_eq!(list[2], Blob::Constant { c: 0.5, n: 4 });
        // 1.0, 2.0, 3.0 as little-endian f32
        assert_eq!(
            list[0],
            Blob::Packed {
                f: 32,
                b: base64(&[0, 0, 128, 63, 0, 0, 0, 64, 0, 0, 64, 64]),
            }
        );
    }

    #[test]
    fn a_non_finite_series_is_packed_not_constant() {
        let mut blobs = Blobs::default();
        blobs.add(&[f64::NAN, f64::NAN], Precision::Single);
        assert!(matches!(blobs.into_list()[0], Blob::Packed { f: 32, .. }));
    }
}
