//! The command line's informational commands: the catalogue, signals, the schedule, the graph.

mod common;

use std::process::Command;

fn blocksim(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_blocksim"))
        .current_dir(common::root())
        .env("NO_COLOR", "1")
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn the_catalogue_lists_every_block_type_and_documents_each() {
    let (code, listing, _) = blocksim(&["blocks"]);
    assert_eq!(code, 0);
    for t in blocksim::blocks::registry() {
        assert!(
            listing.contains(&format!("  {:<20} {}", t.name, t.summary)),
            "{} missing",
            t.name
        );
        let (code, page, err) = blocksim(&["blocks", t.name]);
        assert_eq!(code, 0, "{}: {err}", t.name);
        assert!(
            page.contains("parameters:") && page.contains("ports"),
            "{}:\n{page}",
            t.name
        );
        assert!(!page.contains("cannot show ports"), "{}:\n{page}", t.name);
    }
    let (_, page, _) = blocksim(&["blocks", "pacejka89"]);
    assert!(
        page.contains("a3 [N/deg]")
            && page.contains("in   alpha (width 1, rad)")
            && page.contains("out  fy")
    );
}

#[test]
fn signals_lists_outputs_with_units_and_subsystem_aliases() {
    let (code, text, err) =
        blocksim(&["signals", "diagrams/dlc.yaml", "--variant", "suspension=mr"]);
    assert_eq!(code, 0, "{err}");
    assert!(text.contains("chassis.euler  width 3  [rad]"), "{text}");
    assert!(text.contains("susp_rr.damper.f  width 1  [N]"), "{text}");
    assert!(
        text.contains("corner_rr.deflection  = corner_rr.deflection.out"),
        "{text}"
    );
}

#[test]
fn check_prints_the_schedule_with_the_split_chassis() {
    let (code, text, err) = blocksim(&["check", "diagrams/dlc.yaml", "--variant", "suspension=mr"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        text.starts_with(
            "ok: `dlc`: 84 blocks, 147 connections, 20 continuous and 4 discrete states"
        ),
        "{text}"
    );
    let state = text
        .find("chassis [chassis_6dof] (state-only outputs)")
        .expect("state-only half");
    let dependent = text
        .find("chassis [chassis_6dof] (input-dependent outputs)")
        .expect("input-dependent half");
    let forces = text.find("f_susp [mux]").unwrap();
    assert!(
        state < forces && forces < dependent,
        "the chassis's halves are not around the forces:\n{text}"
    );
}

#[test]
fn graph_writes_dot_with_subsystem_clusters_and_labelled_wires() {
    let (code, dot, _) = blocksim(&["graph", "diagrams/dlc.yaml"]);
    assert_eq!(code, 0);
    assert!(dot.starts_with("digraph \"dlc\""));
    assert!(dot.contains("subgraph \"cluster_susp_rr\""));
    assert!(dot.contains("variant passive"));
    assert!(dot.contains("[label=\"chassis.euler\"]"));
    let (code, svg, err) = blocksim(&["graph", "diagrams/dlc.yaml", "--format", "svg"]);
    if Command::new("dot").arg("-V").output().is_ok() {
        assert_eq!(code, 0, "{err}");
        assert!(svg.contains("<svg"));
    } else {
        assert_eq!(code, 1);
        assert!(err.contains("Graphviz's `dot` is not installed"), "{err}");
    }
}

#[test]
fn docs_blocks_md_is_the_generated_catalogue() {
    let (code, generated, _) = blocksim(&["blocks", "--markdown"]);
    assert_eq!(code, 0);
    let shipped = std::fs::read_to_string(common::path("docs/blocks.md")).unwrap();
    assert!(
        shipped == generated,
        "docs/blocks.md is stale: run `cargo run --release -- blocks --markdown > docs/blocks.md`"
    );
    // every registered type has its section
    for t in blocksim::blocks::registry() {
        assert!(
            shipped.contains(&format!("\n### {}\n", t.name)),
            "{}",
            t.name
        );
    }
}

#[test]
fn the_readme_shows_the_slurm_script_that_ci_runs() {
    let readme = std::fs::read_to_string(common::path("README.md")).unwrap();
    let script = std::fs::read_to_string(common::path("examples/slurm/dlc_sweep.sbatch")).unwrap();
    assert!(
        readme.contains(&format!("```sh\n{script}```")),
        "README.md's Slurm example differs from examples/slurm/dlc_sweep.sbatch (which tests/slurm/run.sh submits)"
    );
    let test = std::fs::read_to_string(common::path("tests/slurm/run.sh")).unwrap();
    assert!(test.contains("examples/slurm/dlc_sweep.sbatch"));
}
