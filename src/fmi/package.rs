//! FMU archives: writing one (`export-fmu`) and unpacking one into a cache folder for the
//! `fmu` block. An FMU is a zip of `modelDescription.xml`, `binaries/<platform>/` and
//! `resources/`.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// The most bytes an FMU may unpack to (a zip bomb stops here).
const MAX_UNPACKED_BYTES: u64 = 2 << 30;
/// The most entries an FMU may have.
const MAX_ENTRIES: usize = 100_000;

/// Writes the zip `path` from `(name inside the archive, bytes)` entries; the file appears
/// whole or not at all (written beside it, then renamed).
pub fn write_fmu(path: &Path, entries: &[(String, Vec<u8>)]) -> std::io::Result<()> {
    let partial = path.with_extension("fmu.partial");
    let written = (|| {
        let file = std::fs::File::create(&partial)?;
        let mut zip = zip::ZipWriter::new(std::io::BufWriter::new(file));
        let options = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated);
        for (name, bytes) in entries {
            zip.start_file(name.as_str(), options)
                .map_err(std::io::Error::other)?;
            zip.write_all(bytes)?;
        }
        zip.finish().map_err(std::io::Error::other)?.flush()
    })();
    match written {
        Ok(()) => std::fs::rename(&partial, path),
        Err(e) => {
            let _ = std::fs::remove_file(&partial);
            Err(e)
        }
    }
}

/// Unpacks the FMU `fmu` into a cache folder of its own (keyed by its content, so an FMU that
/// changes is unpacked again and one that does not is unpacked once); returns the folder. Within
/// one process an FMU whose size and modification time have not changed is not even read again
/// (a sweep builds its `fmu` blocks once per case).
pub fn unpack(fmu: &Path) -> Result<PathBuf, String> {
    type Seen = std::collections::HashMap<PathBuf, (u64, std::time::SystemTime, PathBuf)>;
    static SEEN: std::sync::Mutex<Option<Seen>> = std::sync::Mutex::new(None);
    let stamp = std::fs::metadata(fmu).and_then(|m| Ok((m.len(), m.modified()?)));
    if let Ok((len, modified)) = stamp {
        let seen = SEEN.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((l, m, dir)) = seen.as_ref().and_then(|s| s.get(fmu))
            && (*l, *m) == (len, modified)
            && dir.join("modelDescription.xml").is_file()
        {
            return Ok(dir.clone());
        }
    }
    let dir = unpack_content(fmu)?;
    if let Ok((len, modified)) = stamp {
        let mut seen = SEEN.lock().unwrap_or_else(|e| e.into_inner());
        seen.get_or_insert_with(Default::default)
            .insert(fmu.to_path_buf(), (len, modified, dir.clone()));
    }
    Ok(dir)
}

/// [`unpack`] by the FMU's content hash.
fn unpack_content(fmu: &Path) -> Result<PathBuf, String> {
    let named = |m: String| format!("`{}`: {m}", fmu.display());
    let bytes = std::fs::read(fmu).map_err(|e| named(format!("cannot read the FMU: {e}")))?;
    let hash = crate::files::content_hash(&bytes);
    let cache = std::env::temp_dir().join("blocksim-fmu");
    let dir = cache.join(&hash);
    if dir.join("modelDescription.xml").is_file() {
        return Ok(dir);
    }
    let mut archive = zip::ZipArchive::new(std::io::Cursor::new(&bytes))
        .map_err(|e| named(format!("not an FMU: it is not a zip archive ({e})")))?;
    if archive.len() > MAX_ENTRIES {
        return Err(named(format!(
            "has {} entries, more than {MAX_ENTRIES}",
            archive.len()
        )));
    }
    let staging = cache.join(format!("{hash}.partial-{}", std::process::id()));
    std::fs::create_dir_all(&staging)
        .map_err(|e| named(format!("cannot unpack into `{}`: {e}", staging.display())))?;
    let mut total = 0u64;
    let unpacked = (|| {
        for k in 0..archive.len() {
            let mut entry = archive.by_index(k).map_err(|e| format!("entry {k}: {e}"))?;
            let Some(name) = entry.enclosed_name() else {
                return Err(format!(
                    "entry {k} ({:?}) points outside the archive",
                    entry.name().ok()
                ));
            };
            let target = staging.join(&name);
            if entry.is_dir() {
                std::fs::create_dir_all(&target).map_err(|e| e.to_string())?;
                continue;
            }
            if let Some(parent) = target.parent() {
                std::fs::create_dir_all(parent).map_err(|e| e.to_string())?;
            }
            let mut data = Vec::new();
            let limit = MAX_UNPACKED_BYTES - total;
            (&mut entry)
                .take(limit + 1)
                .read_to_end(&mut data)
                .map_err(|e| format!("entry `{}`: {e}", name.display()))?;
            total += data.len() as u64;
            if total > MAX_UNPACKED_BYTES {
                return Err(format!("unpacks to more than {MAX_UNPACKED_BYTES} bytes"));
            }
            std::fs::write(&target, data).map_err(|e| e.to_string())?;
        }
        Ok(())
    })();
    if let Err(e) = unpacked {
        let _ = std::fs::remove_dir_all(&staging);
        return Err(named(e));
    }
    if !staging.join("modelDescription.xml").is_file() {
        let _ = std::fs::remove_dir_all(&staging);
        return Err(named("not an FMU: it has no modelDescription.xml".into()));
    }
    // another process may have unpacked the same FMU meanwhile: theirs is as good
    if std::fs::rename(&staging, &dir).is_err() {
        let _ = std::fs::remove_dir_all(&staging);
    }
    Ok(dir)
}
