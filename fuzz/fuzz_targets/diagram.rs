//! Fuzz target: any bytes as a diagram file through loading, resolution, wiring, scheduling and
//! compilation. It must end in a model or a located error, never a panic.
#![no_main]

use std::path::Path;

use blocksim::diagram::Overrides;
use blocksim::pipeline::Checked;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    // anchored in diagrams/ so that `use: blocks/…` finds the project's library
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../diagrams/fuzz_input.yaml");
    if let Ok(checked) = Checked::from_text(&path, text.to_string(), &Overrides::default()) {
        let (model, info) = checked.compile();
        let _ = blocksim::metrics::MetricSet::new(&info, &model);
    }
});
