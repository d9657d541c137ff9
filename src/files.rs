//! Reading the user's input files safely: only regular files, never more than a limit (a
//! diagram named `/dev/zero`, or a `sweep.csv` symlinked to `/dev/urandom`, is refused instead
//! of read until memory runs out), and content hashes that name what a run read.

use std::io::Read;
use std::path::Path;

/// Files larger than this are refused before parsing (a diagram is hand-written text).
pub const MAX_FILE_BYTES: u64 = 16 << 20;

/// The largest data file (`from_csv`) read whole: 1 GiB.
pub const MAX_DATA_BYTES: u64 = 1 << 30;

/// Reads the regular file at `path`, refusing anything else (a device, a pipe, a folder) and
/// anything over `limit` bytes. Symlinks are followed, so the file they reach is checked.
/// `what` names the file in messages (`diagram`, `shard table`).
pub fn read_limited(path: &Path, limit: u64, what: &str) -> Result<Vec<u8>, String> {
    let shown = path.display();
    let file =
        std::fs::File::open(path).map_err(|e| format!("cannot read {what} `{shown}`: {e}"))?;
    let meta = file
        .metadata()
        .map_err(|e| format!("cannot read {what} `{shown}`: {e}"))?;
    if !meta.is_file() {
        return Err(format!(
            "{what} `{shown}` is not a regular file (a device, pipe or folder); give the path of a file"
        ));
    }
    let mut bytes = Vec::with_capacity(meta.len().min(limit) as usize);
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| format!("cannot read {what} `{shown}`: {e}"))?;
    if bytes.len() as u64 > limit {
        return Err(format!(
            "{what} `{shown}` has more than {limit} bytes; a file read by blocksim may have at most {limit}"
        ));
    }
    Ok(bytes)
}

/// A stable 64-bit FNV-1a hash of `bytes` as 16 hex digits: the same on every machine and
/// every build, so shards of a sweep can tell whether they ran the same files.
pub fn content_hash(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn devices_and_folders_are_refused() {
        let e = read_limited(Path::new("/dev/zero"), 1024, "f").unwrap_err();
        assert!(e.contains("not a regular file"), "{e}");
        let e = read_limited(Path::new("/"), 1024, "f").unwrap_err();
        assert!(
            e.contains("not a regular file") || e.contains("cannot read"),
            "{e}"
        );
    }

    #[test]
    fn files_over_the_limit_are_refused_and_others_read_whole() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("f");
        std::fs::write(&path, vec![b'x'; 100]).unwrap();
        assert_eq!(read_limited(&path, 100, "f").unwrap().len(), 100);
        let e = read_limited(&path, 99, "f").unwrap_err();
        assert!(e.contains("more than 99 bytes"), "{e}");
    }

    #[test]
    fn the_hash_is_fnv1a() {
        assert_eq!(content_hash(b""), "cbf29ce484222325");
        assert_eq!(content_hash(b"a"), "af63dc4c8601ec8c");
    }
}
