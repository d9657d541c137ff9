//! Compiled code kept for the next model of the same structure: in this process (the cases of a
//! sweep) and on disk (the next run).
//!
//! The key is the programs written out, the numbers written into the code (those a sweep's
//! table holds are not part of it, [`super::program`]), the code generator's target and flags,
//! and blocksim's version. On disk each entry
//! is one file `<hash>.bin` under `$BLOCKSIM_CACHE_DIR` (default `$XDG_CACHE_HOME/blocksim/accel`,
//! else `~/.cache/blocksim/accel`) holding the whole key and the functions' bytes; a file whose
//! key differs is neither used nor replaced. A file is written under a temporary name and then
//! renamed, so a reader never sees half of one.

use std::collections::HashMap;
use std::hash::{Hash, Hasher};
use std::io::Write as _;
use std::path::PathBuf;
use std::sync::{Arc, Mutex, OnceLock};

use super::program::Program;
use super::runtime::Code;

/// The first bytes of a cache file.
const MAGIC: &[u8] = b"blocksim accelerated code 1\n";

/// The most bytes a cache file may have (a larger one is not read).
const MAX_FILE_BYTES: u64 = 1 << 30;

/// Where compiled code came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Source {
    /// Compiled now.
    Compiled,
    /// Compiled earlier in this process (an earlier case of a sweep).
    Memory,
    /// Read from the disk cache.
    Disk,
}

/// Compiled code of this process, with what it was compiled from.
struct Entry {
    programs: Vec<Program>,
    context: String,
    in_code: Vec<Option<u64>>,
    code: Arc<Code>,
}

/// The code of this process's models, by a hash of their programs and context.
fn memory() -> &'static Mutex<HashMap<u64, Vec<Entry>>> {
    static MEMORY: OnceLock<Mutex<HashMap<u64, Vec<Entry>>>> = OnceLock::new();
    MEMORY.get_or_init(Mutex::default)
}

/// The code of `programs` in `context` (blocksim's version, the target) with the numbers
/// `in_code` written into it, compiled by `compile` when neither cache has it; with where it
/// came from, and why it could not be written to disk (when it could not). In this process, a
/// hit costs a hash of the programs' summary and a comparison of the programs; the
/// written-out key is made for the disk only.
pub fn find_or_compile(
    programs: &[Program],
    context: &str,
    in_code: &[Option<f64>],
    compile: impl FnOnce() -> Result<Vec<Vec<u8>>, String>,
) -> Result<(Arc<Code>, Source, Option<String>), String> {
    let in_code: Vec<Option<u64>> = in_code.iter().map(|v| v.map(f64::to_bits)).collect();
    // a summary of the programs (their shapes and ends) picks the entries compared whole
    let hashed = {
        let mut h = rustc_hash::FxHasher::default();
        (context, &in_code).hash(&mut h);
        for p in programs {
            (
                p.instrs.len(),
                p.writes_signals,
                p.instrs.first(),
                p.instrs.last(),
            )
                .hash(&mut h);
        }
        h.finish()
    };
    // held while compiling, so that the parallel cases of a sweep compile a structure once
    let mut memory = memory().lock().unwrap_or_else(|e| e.into_inner());
    let entries = memory.entry(hashed).or_default();
    if let Some(e) = entries
        .iter()
        .find(|e| e.context == context && e.in_code == in_code && e.programs == programs)
    {
        return Ok((e.code.clone(), Source::Memory, None));
    }
    let mut key = context.to_string();
    if in_code.iter().any(Option::is_some) {
        key.push_str(&format!("constants in code {in_code:x?}\n"));
    }
    for program in programs {
        key.push_str(&program.key());
        key.push('\n');
    }
    let file = directory().map(|dir| dir.join(format!("{:032x}.bin", hash(&key))));
    let (code, source, note) = match file.as_ref().and_then(|f| read(f, &key)) {
        Some(bodies) => (map(&bodies)?, Source::Disk, None),
        None => {
            let bodies = compile()?;
            let code = map(&bodies)?;
            let note = match &file {
                Some(file) => write(file, &key, &bodies).err(),
                None => Some("no cache folder (set BLOCKSIM_CACHE_DIR or HOME)".to_string()),
            };
            (code, Source::Compiled, note)
        }
    };
    let code = Arc::new(code);
    entries.push(Entry {
        programs: programs.to_vec(),
        context: context.to_string(),
        in_code,
        code: code.clone(),
    });
    Ok((code, source, note))
}

fn map(bodies: &[Vec<u8>]) -> Result<Code, String> {
    Code::map(bodies).map_err(|e| format!("cannot map executable memory: {e}"))
}

/// The disk cache's folder.
pub fn directory() -> Option<PathBuf> {
    let var = |name| std::env::var_os(name).filter(|v| !v.is_empty());
    if let Some(dir) = var("BLOCKSIM_CACHE_DIR") {
        return Some(PathBuf::from(dir));
    }
    let base = var("XDG_CACHE_HOME")
        .map(PathBuf::from)
        .or_else(|| var("HOME").map(|home| PathBuf::from(home).join(".cache")))?;
    Some(base.join("blocksim").join("accel"))
}

/// A 128-bit hash of the key (the file name; the file holds the whole key).
fn hash(key: &str) -> u128 {
    (u128::from(hash64(&key, 0)) << 64) | u128::from(hash64(&key, 1))
}

/// A 64-bit hash of `value`, seeded by `salt` (the in-process keys and the file names).
pub(crate) fn hash64(value: &impl Hash, salt: u8) -> u64 {
    let mut h = std::collections::hash_map::DefaultHasher::new();
    salt.hash(&mut h);
    value.hash(&mut h);
    h.finish()
}

/// The functions of a cache file, when it exists, holds exactly `key` and is whole.
fn read(file: &std::path::Path, key: &str) -> Option<Vec<Vec<u8>>> {
    if std::fs::metadata(file).ok()?.len() > MAX_FILE_BYTES {
        return None;
    }
    let bytes = std::fs::read(file).ok()?;
    let mut rest = bytes.strip_prefix(MAGIC)?;
    let key_len = number(&mut rest)?;
    if take(&mut rest, key_len)? != key.as_bytes() {
        return None;
    }
    let count = number(&mut rest)?;
    let mut bodies = Vec::with_capacity(count.min(16));
    for _ in 0..count {
        let len = number(&mut rest)?;
        bodies.push(take(&mut rest, len)?.to_vec());
    }
    rest.is_empty().then_some(bodies)
}

/// The next `n` bytes of `rest`.
fn take<'a>(rest: &mut &'a [u8], n: usize) -> Option<&'a [u8]> {
    let (head, tail) = rest.split_at_checked(n)?;
    *rest = tail;
    Some(head)
}

/// The next little-endian `u64` of `rest`.
fn number(rest: &mut &[u8]) -> Option<usize> {
    usize::try_from(u64::from_le_bytes(take(rest, 8)?.try_into().ok()?)).ok()
}

/// Writes a cache file (under a temporary name, then renamed); an existing file is left.
fn write(file: &std::path::Path, key: &str, bodies: &[Vec<u8>]) -> Result<(), String> {
    let fail = |e: std::io::Error| format!("not cached on disk ({}: {e})", file.display());
    if file.exists() {
        return Err(format!(
            "not cached on disk: {} exists with another model",
            file.display()
        ));
    }
    let dir = file.parent().expect("a file in the cache folder");
    std::fs::create_dir_all(dir).map_err(fail)?;
    let mut bytes = MAGIC.to_vec();
    bytes.extend((key.len() as u64).to_le_bytes());
    bytes.extend(key.as_bytes());
    bytes.extend((bodies.len() as u64).to_le_bytes());
    for body in bodies {
        bytes.extend((body.len() as u64).to_le_bytes());
        bytes.extend(body);
    }
    let temporary = file.with_extension(format!("tmp{}", std::process::id()));
    let written = std::fs::File::create_new(&temporary)
        .and_then(|mut f| f.write_all(&bytes))
        .and_then(|()| std::fs::hard_link(&temporary, file));
    let _ = std::fs::remove_file(&temporary);
    written.map_err(fail)
}
