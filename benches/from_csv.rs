//! `from_csv` at scale: reading a 1 000 000-row file (three columns, about 35 MB) and looking
//! up its signal at 1 000 000 increasing times (O(1) amortised from the previous segment).
//! Throughput in BENCHMARKS.md.
//!
//! `cargo bench --bench from_csv`

use std::hint::black_box;
use std::io::Write;

use blocksim::blocks::params::text;
use blocksim::blocks::registry::find_block_type;
use blocksim::blocks::{Context, Inputs, Outputs, Slot, Wanted};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};

const ROWS: usize = 1_000_000;

fn data_file(dir: &std::path::Path) -> std::path::PathBuf {
    let path = dir.join("big.csv");
    let mut f = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
    writeln!(f, "t,speed,grade").unwrap();
    for i in 0..ROWS {
        let t = i as f64 * 0.001;
        writeln!(
            f,
            "{t},{},{}",
            10.0 + (t * 0.7).sin(),
            0.01 * (t * 0.3).cos()
        )
        .unwrap();
    }
    path
}

fn from_csv(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let path = data_file(dir.path());
    let bytes = std::fs::metadata(&path).unwrap().len();
    let ty = find_block_type("from_csv").unwrap();
    let given = || vec![("file", text(path.to_str().unwrap()))];
    let mut group = c.benchmark_group("from_csv");
    group.sample_size(10);
    group.throughput(Throughput::Bytes(bytes));
    group.bench_function("read_1e6_rows", |b| {
        b.iter(|| black_box(ty.instantiate(given()).unwrap()))
    });
    let block = ty.instantiate(given()).unwrap();
    group.throughput(Throughput::Elements(ROWS as u64));
    group.bench_function("lookup_1e6_increasing_times", |b| {
        let slots = [Slot { start: 0, len: 2 }];
        let mut out = [0.0; 2];
        b.iter(|| {
            let mut sum = 0.0;
            for i in 0..ROWS {
                let t = i as f64 * 0.000_999_7;
                let ctx = Context {
                    t,
                    t_step: t,
                    x: &[],
                    xd: &[],
                    u: Inputs::new(&[], &[]),
                    modes: &[],
                };
                block
                    .outputs(&ctx, &mut Outputs::new(&mut out, &slots, Wanted::All))
                    .unwrap();
                sum += out[0];
            }
            black_box(sum)
        })
    });
    group.finish();
}

criterion_group!(benches, from_csv);
criterion_main!(benches);
