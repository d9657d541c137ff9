//! Fuzz target: the command line's file-level inputs. The bytes are split into lines: sweep
//! lists (`--set NAME=V1,V2,…`), a diagram name, a plot name and a metric name that go into a
//! diagram, and an output folder name. Sweeps must count their cases or refuse them, case
//! folder names must stay plain, names must be refused or stay inside the output folder, and
//! an output folder must be begun (and committed) only inside the fuzzing folder.
#![no_main]

use std::path::Path;

use blocksim::commands::sweep::{cases, parse_list};
use blocksim::diagram::Overrides;
use blocksim::output::OutDir;
use blocksim::output::folder::Policy;
use blocksim::pipeline::Checked;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let mut lines = text.split('\n');
    let lists: Vec<_> = lines
        .by_ref()
        .take(4)
        .filter_map(|l| parse_list(l).ok())
        .collect();
    if let Ok(all) = cases(&lists, &[], 1000) {
        for case in &all {
            assert!(!case.dir.contains('/') && !case.dir.starts_with('.') && case.dir.len() <= 80);
        }
    }
    let name = lines.next().unwrap_or("n");
    let plot = lines.next().unwrap_or("p");
    let metric = lines.next().unwrap_or("m");
    let diagram = format!(
        "blocksim: 1\nname: {name:?}\nsolver: {{dt: 0.1, t_end: 0.2}}\nblocks: {{x: {{type: integrator}}, c: {{type: constant}}}}\nconnections: [c.out -> x.in]\nplots: {{{plot:?}: {{series: [{{y: x.out}}]}}}}\nmetrics: {{{metric:?}: {{signal: x.out, reduce: max}}}}\n"
    );
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../diagrams/fuzz_input.yaml");
    if let Ok(checked) = Checked::from_text(&path, diagram, &Overrides::default()) {
        let (_, info) = checked.compile();
        for n in [&info.name]
            .into_iter()
            .chain(info.plots.keys())
            .chain(info.metrics.keys())
        {
            assert!(!n.is_empty() && !n.contains(['/', '.', '\\']), "{n:?} was accepted");
        }
    }
    let root = std::env::temp_dir().join(format!("blocksim-fuzz-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&root);
    let root = std::fs::canonicalize(&root).unwrap();
    // a folder named inside the fuzzing folder (a `..` or absolute name asks for another place)
    let folder = lines.next().unwrap_or("out");
    let names_root = Path::new(folder)
        .components()
        .all(|c| c == std::path::Component::CurDir);
    if names_root || folder.contains("..") || folder.starts_with('/') || folder.contains('\0') {
        return;
    }
    let target = root.join(folder);
    if let Ok(out) = OutDir::begin(&target, &Policy::default(), "{}") {
        assert!(out.staging().starts_with(&root), "{:?}", out.staging());
        assert!(out.target().starts_with(&root), "{:?}", out.target());
        if let Ok(done) = out.commit() {
            assert!(done.starts_with(&root) && done != root, "{done:?}");
            let _ = std::fs::remove_dir_all(&done);
        }
    }
});
