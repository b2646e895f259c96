//! The same printed number is graded once, with one tolerance, wherever it appears (issue 17):
//! every `same_as` of the chapters' `published.toml` names a printed result of some chapter that
//! is not itself a repeat, with the same printed value, precision, count, unit and tolerance,
//! the two quantities they are compared with hold the same golden value, and the two grades agree. Runs on the repository's files; no build needed.

use fascicle::report::grade::grade;
use fascicle::report::Published;
use std::collections::BTreeMap;
use std::path::Path;

const CHAPTERS: [(&str, &str); 4] = [
    ("ch3", "ch3_ex_vivo"),
    ("ch4", "ch4_fe_ultrasound"),
    ("ch5", "ch5_error_study"),
    ("ch6", "ch6_extensions"),
];

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn published() -> Vec<Published> {
    CHAPTERS
        .iter()
        .map(|(_, folder)| {
            let file = root().join("chapters").join(folder).join("published.toml");
            Published::parse(&file, &std::fs::read_to_string(&file).unwrap()).unwrap()
        })
        .collect()
}

/// Every golden value by quantity name, over all chapters.
fn goldens() -> BTreeMap<String, f64> {
    let mut out = BTreeMap::new();
    for (id, _) in CHAPTERS {
        let file = root().join("tests/golden").join(format!("{id}.json"));
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(file).unwrap()).unwrap();
        for (name, q) in json.as_object().unwrap() {
            if let Some(v) = q["value"].as_f64() {
                out.insert(name.clone(), v);
            }
        }
    }
    out
}

#[test]
fn a_repeated_number_takes_the_first_ones_rule_and_value() {
    let all = published();
    let by_id: BTreeMap<&str, _> = all
        .iter()
        .flat_map(|p| p.number.iter())
        .map(|n| (n.id.as_str(), n))
        .collect();
    let goldens = goldens();
    let mut repeats = 0;
    for n in all.iter().flat_map(|p| p.number.iter()) {
        let Some(first) = &n.same_as else { continue };
        repeats += 1;
        let f = by_id
            .get(first.as_str())
            .unwrap_or_else(|| panic!("{}: same_as {first} is no printed number", n.id));
        assert!(f.same_as.is_none(), "{}: {first} is itself a repeat", n.id);
        assert_eq!(f.role, n.role, "{}", n.id);
        assert_eq!(f.value(), n.value(), "{}: printed value", n.id);
        assert_eq!(f.decimals, n.decimals, "{}: precision", n.id);
        assert_eq!(f.n, n.n, "{}: count", n.id);
        // The SD printed beside a mean is its own number (a repeat may print it or not); the
        // grades are compared below.
        assert_eq!(f.unit, n.unit, "{}: unit", n.id);
        assert_eq!(f.acceptable, n.acceptable, "{}: tolerance", n.id);
        // A graded SD of a repeat repeats the first one's graded SD (`PublishedNumber::sd_number`),
        // unless the first printing has none and the SD is printed first here.
        if n.sd_printed_first {
            assert!(
                f.sd.is_none(),
                "{}: its SD is marked printed first here, but {first} prints one",
                n.id
            );
        } else if n.sd_quantity.is_some() {
            assert!(
                f.sd_quantity.is_some() && f.sd == n.sd,
                "{}: its SD is graded as a repeat of {first}'s, which has none or another",
                n.id
            );
        }
        let value = |m: &fascicle::report::PublishedNumber| {
            m.quantity.as_deref().and_then(|q| goldens.get(q)).copied()
        };
        match (value(f), value(n)) {
            (Some(a), Some(b)) => assert!(
                a == b || (a - b).abs() <= 1e-9 * a.abs().max(1.0),
                "{}: {b} against {first}'s {a}",
                n.id
            ),
            (None, None) => {} // neither is computed (an empty subset): both grade 0
            (a, b) => panic!("{}: one of the pair is computed ({a:?}, {b:?})", n.id),
        }
        assert_eq!(
            grade(f, value(f)).grade,
            grade(n, value(n)).grade,
            "{}: graded unlike {first}",
            n.id
        );
    }
    assert!(repeats > 0, "no repeat is marked");
}

#[test]
fn a_repeat_of_a_missing_number_is_refused() {
    let file = Path::new("published.toml");
    let text = "[[number]]\nid = \"a\"\nprinted = \"1\"\ndecimals = 0\nunit = \"\"\nsource = \"s\"\ndescription = \"d\"\nrole = \"result\"\nquantity = \"q\"\nsame_as = \"a\"\n";
    let e = Published::parse(file, text).unwrap_err().to_string();
    assert!(e.contains("same_as"), "{e}");
}
