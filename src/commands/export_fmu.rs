//! `blocksim export-fmu`: a diagram as a co-simulation FMU (FMI 2.0 or 3.0, x86_64 Linux): its
//! `modelDescription.xml`, blocksim's library as the binary, and the diagram with every file it
//! reads under `resources/`.

use std::path::{Path, PathBuf};

use super::Exit;
use crate::diagram::Overrides;
use crate::diagram::resolve::project_root;
use crate::error::DiagramError;
use crate::fmi::description::{FmiVersion, Header, model_description};
use crate::fmi::{MANIFEST, Manifest};

/// What `export-fmu` was asked for.
#[derive(Debug, Clone)]
pub struct ExportSpec {
    /// The diagram.
    pub diagram: PathBuf,
    /// `--set` and `--variant`, kept as the FMU's settings.
    pub overrides: Overrides,
    /// The FMU file to write (`NAME.fmu`: `NAME` is its model identifier).
    pub out: PathBuf,
    /// FMI 2.0 or 3.0.
    pub version: FmiVersion,
    /// Replace `out` if it exists.
    pub force: bool,
}

/// The file name of blocksim's shared library (the FMU's binary), beside the executable.
const LIBRARY: &str = "libblocksim.so";

/// Runs `export-fmu`.
pub fn command(spec: &ExportSpec) -> Exit {
    match export(spec) {
        Ok(text) => Exit::stdout(0, text),
        Err(Failure::Diagram(e)) => Exit::diagram(e),
        Err(Failure::Message(m)) => Exit::message(1, m),
    }
}

enum Failure {
    Diagram(DiagramError),
    Message(String),
}

impl From<String> for Failure {
    fn from(m: String) -> Self {
        Failure::Message(m)
    }
}

fn export(spec: &ExportSpec) -> Result<String, Failure> {
    let identifier = model_identifier(&spec.out)?;
    if spec.out.exists() && !spec.force {
        return Err(format!(
            "`{}` exists; pass --force to replace it",
            spec.out.display()
        )
        .into());
    }
    let (model, info) =
        crate::pipeline::build(&spec.diagram, &spec.overrides).map_err(Failure::Diagram)?;
    let variables = crate::fmi::variables::variables(&model, &info).map_err(Failure::Diagram)?;
    let mut entries: Vec<(String, Vec<u8>)> = Vec::new();
    // the project's files, at their places relative to its root
    let top = info
        .path
        .canonicalize()
        .map_err(|e| format!("`{}`: {e}", info.path.display()))?;
    let root = project_root(top.parent().unwrap_or(Path::new("/")));
    let relative = |path: &Path| -> Result<String, String> {
        path.strip_prefix(&root).map(|p| p.to_string_lossy().into_owned()).map_err(|_| {
            format!(
                "`{}` is outside the diagram's project `{}`: an FMU carries the project's files only",
                path.display(),
                root.display()
            )
        })
    };
    let mut hashes = String::new();
    for (path, hash) in &info.files {
        let bytes = std::fs::read(path).map_err(|e| format!("`{}`: {e}", path.display()))?;
        entries.push((format!("resources/{}", relative(path)?), bytes));
        hashes.push_str(hash);
    }
    entries.push((
        "resources/blocksim.toml".into(),
        b"# the project root of this FMU's resources\n".to_vec(),
    ));
    let token = crate::files::content_hash(
        format!(
            "{hashes}|{:?}|{:?}|{}",
            spec.overrides.sets,
            spec.overrides.variants,
            env!("CARGO_PKG_VERSION")
        )
        .as_bytes(),
    );
    let manifest = Manifest {
        diagram: relative(&top)?,
        token: token.clone(),
        sets: spec.overrides.sets.clone(),
        variants: spec.overrides.variants.clone(),
    };
    let json = serde_json::to_vec_pretty(&manifest).map_err(|e| e.to_string())?;
    entries.push((format!("resources/{MANIFEST}"), json));
    let solver = &info.solver;
    let step = if solver.method.is_variable_step() {
        solver
            .output_dt
            .unwrap_or((solver.t_end - solver.t0) / 500.0)
    } else {
        solver.dt
    };
    let header = Header {
        model_name: info.name.clone(),
        model_identifier: identifier.clone(),
        description: info.description.trim().to_string(),
        token,
        experiment: (solver.t0, solver.t_end, step),
    };
    let xml = model_description(spec.version, &header, &variables);
    entries.push(("modelDescription.xml".into(), xml.into_bytes()));
    let library = library_path()?;
    let binary = std::fs::read(&library).map_err(|e| format!("`{}`: {e}", library.display()))?;
    entries.push((
        format!(
            "binaries/{}/{identifier}.so",
            spec.version.platform_folder()
        ),
        binary,
    ));
    crate::fmi::package::write_fmu(&spec.out, &entries)
        .map_err(|e| format!("cannot write `{}`: {e}", spec.out.display()))?;
    let count = |c| variables.iter().filter(|v| v.causality == c).count();
    use crate::fmi::variables::Causality;
    Ok(format!(
        "wrote `{}`: FMI {} co-simulation, {} parameters, {} inputs, {} outputs, {} locals",
        spec.out.display(),
        match spec.version {
            FmiVersion::Two => "2.0",
            FmiVersion::Three => "3.0",
        },
        count(Causality::Parameter),
        count(Causality::Input),
        count(Causality::Output),
        count(Causality::Local)
    ))
}

/// `NAME` of `NAME.fmu`: it names the binary, so it must be a C identifier.
fn model_identifier(out: &Path) -> Result<String, String> {
    let fmu = out.extension().is_some_and(|e| e == "fmu");
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let identifier = !stem.is_empty()
        && stem.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        && !stem.starts_with(|c: char| c.is_ascii_digit());
    if fmu && identifier {
        Ok(stem)
    } else {
        Err(format!(
            "--out `{}`: name the FMU NAME.fmu with NAME letters, digits and `_` (not starting with a digit): NAME becomes its model identifier and the name of its binary",
            out.display()
        ))
    }
}

/// blocksim's shared library, built beside the executable by `cargo build --release`.
fn library_path() -> Result<PathBuf, String> {
    let exe =
        std::env::current_exe().map_err(|e| format!("cannot find the blocksim executable: {e}"))?;
    let dir = exe.parent().unwrap_or(Path::new("."));
    // `cargo build` puts it beside the executable; `cargo test` builds it in deps/ only and
    // leaves the one beside the executable as the last `cargo build` made it: the newer wins
    let modified = |p: &PathBuf| std::fs::metadata(p).and_then(|m| m.modified()).ok();
    let candidates = [dir.join(LIBRARY), dir.join("deps").join(LIBRARY)];
    candidates.into_iter().filter_map(|p| Some((modified(&p)?, p))).max().map(|(_, p)| p).ok_or_else(|| {
        format!(
            "the FMU's binary `{}` is missing beside `{}`: `cargo build --release` builds it with the executable",
            LIBRARY,
            exe.display()
        )
    })
}
