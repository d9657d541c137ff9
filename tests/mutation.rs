//! Property test: mutated example diagrams (lines deleted or duplicated, keys renamed, numbers
//! changed, the file cut short) always load into a model or into a located error — never a
//! panic, never an error without a place.

use std::path::PathBuf;

use blocksim::diagram::Overrides;
use blocksim::pipeline::Checked;
use proptest::prelude::*;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The example diagrams and library files, as (path, text).
fn examples() -> Vec<(PathBuf, String)> {
    [
        "diagrams/dlc.yaml",
        "diagrams/quarter_car.yaml",
        "diagrams/quarter_car_variants.yaml",
        "diagrams/mass_spring_damper.yaml",
        "blocks/suspension/mr_fuzzy.yaml",
        "blocks/controller/fuzzy_mr_paper.yaml",
        "blocks/wheel_corner.yaml",
    ]
    .iter()
    .map(|p| {
        let path = root().join(p);
        let text = std::fs::read_to_string(&path).unwrap();
        (path, text)
    })
    .collect()
}

/// One edit of a diagram's text.
#[derive(Debug, Clone)]
enum Mutation {
    DeleteLine(usize),
    DuplicateLine(usize),
    RenameKey(usize, String),
    ChangeNumber(usize, String),
    Cut(usize),
    Insert(usize, char),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let number = prop_oneof![
        Just("0".to_string()),
        Just("-1".to_string()),
        Just("1e308".to_string()),
        Just("-0.0".to_string()),
        Just(".nan".to_string()),
        Just("\"1/0\"".to_string()),
        Just("[1, 2]".to_string()),
        (-1e6f64..1e6).prop_map(|x| format!("{x}")),
    ];
    prop_oneof![
        any::<usize>().prop_map(Mutation::DeleteLine),
        any::<usize>().prop_map(Mutation::DuplicateLine),
        (any::<usize>(), "[a-z_]{1,8}").prop_map(|(i, k)| Mutation::RenameKey(i, k)),
        (any::<usize>(), number).prop_map(|(i, n)| Mutation::ChangeNumber(i, n)),
        any::<usize>().prop_map(Mutation::Cut),
        (
            any::<usize>(),
            prop::sample::select(vec![
                '{', '}', '[', ']', ':', '-', '"', '\t', '\n', '#', '&', '*', '>'
            ])
        )
            .prop_map(|(i, c)| Mutation::Insert(i, c)),
    ]
}

fn apply(text: &str, m: &Mutation) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    if lines.is_empty() {
        // an earlier cut left nothing to edit line by line
        return format!(
            "{text}{}",
            if let Mutation::Insert(_, c) = m {
                c.to_string()
            } else {
                String::new()
            }
        );
    }
    let n = lines.len();
    match m {
        Mutation::DeleteLine(i) => {
            lines.remove(i % n);
        }
        Mutation::DuplicateLine(i) => {
            let line = lines[i % n].clone();
            lines.insert(i % n, line);
        }
        Mutation::RenameKey(i, key) => {
            let line = &mut lines[i % n];
            if let Some(colon) = line.find(':') {
                let indent = line.len() - line.trim_start().len();
                let start = indent + usize::from(line[indent..].starts_with("- "));
                if start < colon {
                    line.replace_range(start..colon, key);
                }
            }
        }
        Mutation::ChangeNumber(i, number) => {
            let line = &mut lines[i % n];
            let digits: Vec<usize> = line
                .char_indices()
                .filter(|(_, c)| c.is_ascii_digit())
                .map(|(k, _)| k)
                .collect();
            if let Some(&start) = digits.first() {
                let end = line[start..]
                    .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == 'e'))
                    .map_or(line.len(), |e| start + e);
                line.replace_range(start..end, number);
            }
        }
        Mutation::Cut(i) => {
            let all = lines.join("\n");
            let mut cut = i % all.len().max(1);
            while !all.is_char_boundary(cut) {
                cut -= 1;
            }
            return all[..cut].to_string();
        }
        Mutation::Insert(i, c) => {
            let all = lines.join("\n");
            let mut at = i % all.len().max(1);
            while !all.is_char_boundary(at) {
                at -= 1;
            }
            return format!("{}{c}{}", &all[..at], &all[at..]);
        }
    }
    lines.join("\n")
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1024, ..ProptestConfig::default() })]

    #[test]
    fn mutated_diagrams_load_or_fail_with_a_located_error(
        which in 0usize..7,
        mutations in prop::collection::vec(mutation(), 1..4),
    ) {
        let (path, text) = &examples()[which];
        let mutated = mutations.iter().fold(text.clone(), |t, m| apply(&t, m));
        match Checked::from_text(path, mutated, &Overrides::default()) {
            Ok(checked) => {
                let (model, info) = checked.compile();
                if let Err(e) = blocksim::metrics::MetricSet::new(&info, &model) {
                    prop_assert!(e.loc.is_some(), "metric error without a place: {e}");
                }
            }
            Err(e) => {
                prop_assert!(!e.message.is_empty());
                prop_assert!(e.loc.is_some(), "error without a place: {e}");
            }
        }
    }
}
