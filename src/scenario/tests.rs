//! Unit tests of the scenario module: defaults, overrides, spans, error collection, sweeps and hashes.

use super::*;
use crate::engine::Engine;

fn set(items: &[&str]) -> Vec<String> {
    items.iter().map(|s| s.to_string()).collect()
}

fn errors_of(text: &str, overrides: &[&str]) -> Vec<ScenarioError> {
    match load_str(text, "x.toml", &set(overrides)) {
        Ok(s) => panic!("expected errors, got {s:?}"),
        Err(e) => e.0,
    }
}

#[test]
fn defaults_round_trip() {
    let s = load_str(&defaults_toml(), "default.toml", &[]).expect("defaults parse");
    assert_eq!(s, Scenario::default());
}

#[test]
fn default_file_matches_generated_defaults() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/default.toml");
    let file = std::fs::read_to_string(&path).expect("scenarios/default.toml exists");
    assert_eq!(
        file,
        defaults_toml(),
        "scenarios/default.toml is stale; regenerate it from defaults_toml()"
    );
}

#[test]
fn builtin_is_default_and_empty_file_is_default() {
    assert_eq!(builtin(&[]).expect("builtin"), Scenario::default());
    assert_eq!(
        load_str("", "empty.toml", &[]).expect("empty"),
        Scenario::default()
    );
}

#[test]
fn spec_table_covers_every_field_exactly_once() {
    let flat: Vec<String> = flat_all(&Scenario::default())
        .into_iter()
        .map(|(k, _)| k)
        .collect();
    let mut spec: Vec<String> = PARAMS.iter().map(|p| p.key.to_string()).collect();
    spec.sort();
    assert_eq!(flat, spec);
    for p in PARAMS {
        assert!(p.doc.ends_with('.'), "{}: doc is a sentence", p.key);
    }
}

#[test]
fn overrides_parse_toml_or_bare_strings() {
    let s = builtin(&set(&[
        "world.robots=30",
        "duration = 300",
        "avoidance.selector=fixed:0",
        r#"avoidance.actions=["original"]"#,
        "name=my run",
        "learning.reward=aei",
        "seeds=5",
    ]))
    .expect("overrides apply");
    assert_eq!(s.world().unwrap().robots, 30);
    assert_eq!(s.duration, 300.0);
    assert_eq!(s.avoidance.selector.text(), "fixed:0");
    assert_eq!(
        s.avoidance.actions,
        vec![crate::avoidance::Method::Original]
    );
    assert_eq!(s.name, "my run");
    assert_eq!(s.learning.reward, crate::learning::RewardKind::Aei);
    assert_eq!(s.seeds.to_vec(), vec![0, 1, 2, 3, 4]);
}

#[test]
fn override_of_string_key_takes_raw_text() {
    let s = builtin(&set(&["name=2024", "avoidance.actions=original"])).expect("applies");
    assert_eq!(s.name, "2024");
    assert_eq!(
        s.avoidance.actions,
        vec![crate::avoidance::Method::Original]
    );
}

#[test]
fn override_replaces_file_value_and_its_error() {
    let text = "[world]\nrobots = -3\n";
    let s = load_str(text, "x.toml", &set(&["world.robots=12"])).expect("override wins");
    assert_eq!(s.world().unwrap().robots, 12);
}

#[test]
fn override_errors_name_set() {
    let errs = errors_of("", &["world.robtos=3", "world.robots=abc", "nonsense"]);
    assert_eq!(errs.len(), 3, "{errs:?}");
    assert!(
        errs.iter()
            .all(|e| e.file() == "--set" && e.line().is_none())
    );
    let unknown = errs
        .iter()
        .find(|e| e.key() == "world.robtos")
        .expect("unknown key reported");
    match unknown {
        ScenarioError::UnknownKey { allowed, .. } => assert!(allowed.iter().any(|k| k == "robots")),
        other => panic!("expected UnknownKey, got {other:?}"),
    }
    assert!(
        unknown
            .to_string()
            .starts_with("--set: world.robtos: unknown key (did you mean `robots`?)")
    );
    let wrong = errs
        .iter()
        .find(|e| e.key() == "world.robots")
        .expect("wrong type reported");
    assert!(
        matches!(wrong, ScenarioError::WrongType { .. }),
        "{wrong:?}"
    );
    assert!(
        errs.iter()
            .any(|e| e.message().contains("expected KEY=VALUE"))
    );
}

#[test]
fn override_naming_a_table_is_an_error() {
    let errs = errors_of("", &["world=3"]);
    assert_eq!(errs.len(), 1);
    assert!(errs[0].message().contains("is a table"), "{}", errs[0]);
}

#[test]
fn errors_have_exact_shape_and_spans() {
    let text = "name = \"a\"\n[world]\nrobots = -3\n  colors = 0\n[learning]\nreward = \"xx\"\n";
    let errs = errors_of(text, &[]);
    let lines: Vec<String> = errs.iter().map(|e| e.to_string()).collect();
    assert_eq!(
        lines,
        vec![
            "x.toml:3:1: world.robots: expected an integer in 1..=100000, got -3",
            "x.toml:4:3: world.colors: expected an integer in 1..=64, got 0",
            "x.toml:6:1: learning.reward: expected one of \"ei\", \"aei\", got \"xx\"",
        ]
    );
    assert_eq!(ScenarioErrors(errs).to_string(), lines.join("\n"));
}

#[test]
fn dotted_and_inline_keys_are_located() {
    let text = "duration = 10\nworld.robots = 0\nplanning = { crowding_cost = -1 }\n";
    let errs = errors_of(text, &[]);
    let at: Vec<(String, usize, usize)> = errs
        .iter()
        .map(|e| {
            (
                e.key().to_string(),
                e.line().unwrap_or(0),
                e.column().unwrap_or(0),
            )
        })
        .collect();
    assert_eq!(
        at,
        vec![
            ("world.robots".to_string(), 2, 7),
            ("planning.crowding_cost".to_string(), 3, 14),
        ]
    );
}

#[test]
fn columns_count_characters_not_bytes() {
    let errs = errors_of("name = \"é\"; robots = 1\n", &[]);
    assert_eq!(errs.len(), 1);
    assert!(
        matches!(errs[0], ScenarioError::Syntax { .. }),
        "{:?}",
        errs[0]
    );
    let text = "name = \"éé\"\n[world]\n  ß = 1\n";
    let errs = errors_of(text, &[]);
    assert_eq!(
        errs[0].to_string().split(": ").next(),
        Some("x.toml:3:3"),
        "{}",
        errs[0]
    );
}

#[test]
fn all_problems_of_a_file_are_collected() {
    let text = "\
dt = 0.5
bogus = 1
[world]
robots = 2.5
initial_inventory = 1.5
[avoidance]
actions = []
[sweep]
\"world.robots\" = [10, 0]
";
    let errs = errors_of(text, &[]);
    let keys: Vec<&str> = errs.iter().map(|e| e.key()).collect();
    assert_eq!(
        keys,
        vec![
            "dt",
            "bogus",
            "world.robots",
            "world.initial_inventory",
            "avoidance.actions",
            "sweep.\"world.robots\""
        ],
        "{errs:#?}"
    );
    assert_eq!(errs[5].line(), Some(9));
    assert_eq!(errs[5].column(), Some(23));
}

#[test]
fn syntax_errors_report_line_and_column() {
    let errs = errors_of("duration = 600\n[world\nrobots = 3\n", &[]);
    assert!(!errs.is_empty());
    assert!(
        errs.iter()
            .all(|e| matches!(e, ScenarioError::Syntax { .. }))
    );
    assert_eq!(errs[0].line(), Some(2), "{}", errs[0]);
    assert!(errs[0].to_string().starts_with("x.toml:2:"), "{}", errs[0]);
    let dup = errors_of("dt = 0.01\ndt = 0.02\n", &[]);
    assert_eq!(dup[0].line(), Some(2), "{}", dup[0]);
}

#[test]
fn integers_accepted_for_floats_but_not_floats_for_integers() {
    let s = load_str("duration = 600\nwarmup = 30\n", "x.toml", &[]).expect("ints for floats");
    assert_eq!((s.duration, s.warmup), (600.0, 30.0));
    let errs = errors_of("[world]\nrobots = 20.0\n", &[]);
    assert_eq!(
        errs[0].to_string(),
        "x.toml:2:1: world.robots: expected an integer in 1..=100000, got a float 20.0"
    );
}

#[test]
fn non_finite_floats_are_out_of_range() {
    let errs = errors_of("duration = inf\ndt = nan\n", &[]);
    assert_eq!(errs.len(), 2);
    assert!(
        errs.iter()
            .all(|e| matches!(e, ScenarioError::OutOfRange { .. }))
    );
}

#[test]
fn cross_field_rules() {
    let errs = errors_of("duration = 100.0\nwarmup = 100.0\n", &[]);
    assert_eq!(errs.len(), 1);
    assert_eq!(errs[0].key(), "warmup");
    assert_eq!(errs[0].line(), Some(2));
    let errs = errors_of("[world]\nbucket_capacity = 3\n", &[]);
    assert_eq!(
        errs[0].to_string(),
        "x.toml:2:1: world.bundle_size: expected an integer in 1..=bucket_capacity = 1..=3, got 4"
    );
    // A key that is itself wrong does not also produce a cross-field error.
    let errs = errors_of("duration = -1\nwarmup = 570\n", &[]);
    assert_eq!(errs.len(), 1);
    assert_eq!(errs[0].key(), "duration");
}

#[test]
fn seeds_count_or_list() {
    let s = load_str("seeds = 3\n", "x.toml", &[]).expect("count");
    assert_eq!(s.seeds, Seeds::Count(3));
    let s = load_str("seeds = [4, 9]\n", "x.toml", &[]).expect("list");
    assert_eq!(s.seeds, Seeds::List(vec![4, 9]));
    let s = load_str("seed = 7\n", "x.toml", &[]).expect("seed alone");
    assert_eq!(s.seeds.to_vec(), vec![7]);
    for bad in [
        "seeds = 0",
        "seeds = []",
        "seeds = [1, 1]",
        "seeds = [-1]",
        "seeds = \"all\"",
    ] {
        let errs = errors_of(bad, &[]);
        assert_eq!(errs.len(), 1, "{bad}: {errs:?}");
        assert_eq!(errs[0].key(), "seeds");
    }
}

#[test]
fn quoted_dotted_key_at_top_level_is_unknown() {
    let errs = errors_of("\"world.robots\" = 3\n", &[]);
    assert_eq!(errs.len(), 1);
    assert!(matches!(errs[0], ScenarioError::UnknownKey { .. }));
}

#[test]
fn sweep_values_are_checked_and_canonical() {
    let text = "\
duration = 600
warmup = 500
[sweep]
\"world.robots\" = [10, 20]
duration = [700, 800.5]
learning.reward = [\"ei\", \"aei\"]
";
    let s = load_str(text, "x.toml", &[]).expect("valid sweep");
    assert_eq!(
        s.sweep["world.robots"],
        vec![toml::Value::Integer(10), toml::Value::Integer(20)]
    );
    assert_eq!(
        s.sweep["duration"],
        vec![toml::Value::Float(700.0), toml::Value::Float(800.5)]
    );
    assert_eq!(s.sweep["learning.reward"].len(), 2);
}

#[test]
fn sweep_errors_name_the_axis_and_line() {
    let text = "\
warmup = 500
[sweep]
\"world.robtos\" = [1]
\"world.robots\" = [10, -1]
\"duration\" = [400]
\"avoidance.actions\" = [[\"original\"]]
\"seed\" = [1, 2]
";
    let errs = errors_of(text, &[]);
    let got: Vec<(String, usize)> = errs
        .iter()
        .map(|e| (e.key().to_string(), e.line().unwrap_or(0)))
        .collect();
    assert_eq!(
        got,
        vec![
            ("sweep.\"world.robtos\"".to_string(), 3),
            ("sweep.\"world.robots\"".to_string(), 4),
            ("sweep.\"duration\"".to_string(), 5),
            ("sweep.\"avoidance.actions\"".to_string(), 6),
            ("sweep.\"seed\"".to_string(), 7),
        ],
        "{errs:#?}"
    );
    assert!(errs[1].message().contains("got -1"), "{}", errs[1]);
    assert!(
        errs[2].message().contains("with this value, warmup"),
        "{}",
        errs[2]
    );
}

#[test]
fn sweep_override() {
    let s = builtin(&set(&["sweep.\"world.robots\"=[5, 6]"])).expect("sweep override");
    assert_eq!(s.sweep["world.robots"].len(), 2);
}

#[test]
fn with_value_applies_one_key() {
    let base = Scenario::default();
    let s = with_value(&base, "world.robots", &toml::Value::Integer(40)).expect("applies");
    assert_eq!(s.world().unwrap().robots, 40);
    assert_eq!(s.seeds, base.seeds);
    assert!(with_value(&base, "world.robots", &toml::Value::Integer(0)).is_err());
    assert!(with_value(&base, "world.nope", &toml::Value::Integer(0)).is_err());
}

#[test]
fn hash_names_configuration_and_run_id_names_run() {
    let a = Scenario::default();
    let mut b = a.clone();
    b.seed = 5;
    b.seeds = Seeds::Count(10);
    b.sweep
        .insert("world.robots".into(), vec![toml::Value::Integer(3)]);
    assert_eq!(scenario_hash(&a), scenario_hash(&b));
    assert_eq!(scenario_hash(&a).len(), 64);
    assert_ne!(run_id(&a), run_id(&b));
    assert_eq!(run_id(&a).len(), 16);
    let c = with_value(&a, "world.robots", &toml::Value::Integer(21)).unwrap();
    assert_ne!(scenario_hash(&a), scenario_hash(&c));
    let mut d = b.clone();
    d.seeds = Seeds::Count(1);
    assert_eq!(run_id(&b), run_id(&d));
    let mut huge = a.clone();
    huge.seed = u64::MAX;
    assert_ne!(run_id(&huge), run_id(&a));
    assert!(canonical_text(&a, false).contains("[world]"));
}

#[test]
fn flat_params_are_sorted_leaves_without_seeds_and_sweep() {
    let flat = flat_params(&Scenario::default());
    assert_eq!(flat.len(), PARAMS.len() - 1);
    assert!(flat.windows(2).all(|w| w[0].0 < w[1].0));
    assert!(flat.iter().all(|(k, _)| k != "seeds" && k != "sweep"));
    let get = |k: &str| {
        flat.iter()
            .find(|(key, _)| key == k)
            .map(|(_, v)| v.clone())
    };
    assert_eq!(get("world.robots"), Some(toml::Value::Integer(20)));
    assert_eq!(get("seed"), Some(toml::Value::Integer(0)));
    assert_eq!(
        get("avoidance.actions"),
        Some(toml::Value::Array(vec![toml::Value::String(
            "original".into()
        )]))
    );
}

#[test]
fn io_error_names_the_file() {
    let path = std::path::Path::new("/nonexistent/broth/scenario.toml");
    let errs = load(path, &[]).expect_err("missing file").0;
    assert_eq!(errs.len(), 1);
    assert!(matches!(errs[0], ScenarioError::Io { .. }));
    assert!(
        errs[0]
            .to_string()
            .starts_with("/nonexistent/broth/scenario.toml: cannot read the file")
    );
}

const TWO_GROUPS: &str = "\
[avoidance]
actions = [\"best_evade:0.02\", \"best_evade:2.0\"]
selector = \"ei_adaptation\"
[[avoidance.groups]]
robots = 6
selector = \"fixed:0\"
[[avoidance.groups]]
robots = 4
selector = \"random\"
";

fn group(robots: u32, selector: &str) -> GroupParams {
    let l = LearningParams::default().selector_params();
    GroupParams {
        robots,
        selector: crate::learning::SelectorSpec::parse(selector, 2, l).expect("a valid selector"),
    }
}

#[test]
fn groups_load_in_order() {
    let s = load_str(TWO_GROUPS, "x.toml", &[]).expect("two groups load");
    assert_eq!(
        s.avoidance.groups,
        vec![group(6, "fixed:0"), group(4, "random")]
    );
    assert_eq!(s.avoidance.selector.text(), "ei_adaptation");
    let inline = "[avoidance]\nactions = [\"original\", \"best_evade:2.0\"]\n\
                  groups = [{ robots = 6, selector = \"fixed:0\" }, { selector = \"random\", robots = 4 }]\n";
    let t = load_str(inline, "x.toml", &[]).expect("inline groups load");
    assert_eq!(t.avoidance.groups, s.avoidance.groups);
    // All robots in groups is fine; the default has none.
    let all = load_str(TWO_GROUPS, "x.toml", &set(&["world.robots=10"])).expect("10 of 10");
    assert_eq!(all.avoidance.groups.len(), 2);
    assert!(builtin(&[]).expect("builtin").avoidance.groups.is_empty());
}

#[test]
fn groups_override_replaces_file_groups() {
    let s = load_str(
        TWO_GROUPS,
        "x.toml",
        &set(&[r#"avoidance.groups=[{robots=3, selector="fixed:1"}]"#]),
    )
    .expect("override applies");
    assert_eq!(s.avoidance.groups, vec![group(3, "fixed:1")]);
    let s = load_str(TWO_GROUPS, "x.toml", &set(&["avoidance.groups = []"])).expect("cleared");
    assert!(s.avoidance.groups.is_empty());
    let s = builtin(&set(&[
        r#"avoidance.groups=[{robots=6, selector="fixed:0"}]"#,
    ]))
    .expect("override on the built-in world");
    assert_eq!(s.avoidance.groups, vec![group(6, "fixed:0")]);
    let errs = errors_of(
        "",
        &[
            r#"avoidance.groups=[{robots=6, selector="fixed:0"}"#,
            r#"avoidance.groups=[{robots=0, selectr="fixed:0"}]"#,
        ],
    );
    let lines: Vec<String> = errs.iter().map(|e| e.to_string()).collect();
    assert_eq!(lines.len(), 3, "{lines:#?}");
    let has = |prefix: &str| lines.iter().any(|l| l.starts_with(prefix));
    assert!(
        lines.iter().any(|l| {
            l.starts_with("--set: avoidance.groups: expected an array of tables")
                && l.contains("is not TOML")
        }),
        "{lines:#?}"
    );
    assert!(
        has("--set: avoidance.groups[1].robots: expected an integer in 1..=100000, got 0"),
        "{lines:#?}"
    );
    assert!(
        has("--set: avoidance.groups[1].selectr: unknown key (did you mean `selector`?)"),
        "{lines:#?}"
    );
}

#[test]
fn group_errors_are_located() {
    let text = "\
[avoidance]
actions = [\"original\", \"best_evade:2.0\"]
groups = [{ robots = 2, selector = \"fixed:0\", colour = 1 },
  { robots = 1.5, selector = 3 }, 7, { robots = 1 }]
";
    let errs = errors_of(text, &[]);
    let got: Vec<(String, usize, usize)> = errs
        .iter()
        .map(|e| {
            (
                e.key().to_string(),
                e.line().unwrap_or(0),
                e.column().unwrap_or(0),
            )
        })
        .collect();
    assert_eq!(
        got,
        vec![
            ("avoidance.groups[1].colour".to_string(), 3, 47),
            ("avoidance.groups[2].robots".to_string(), 4, 5),
            ("avoidance.groups[2].selector".to_string(), 4, 19),
            ("avoidance.groups[3]".to_string(), 4, 35),
            ("avoidance.groups[4]".to_string(), 4, 38),
        ],
        "{errs:#?}"
    );
    assert!(
        matches!(errs[0], ScenarioError::UnknownKey { .. }),
        "{}",
        errs[0]
    );
    assert!(
        errs[4].message().contains("missing key `selector`"),
        "{}",
        errs[4]
    );
    // A single-bracket [avoidance.groups] is a table, not a list of them.
    let errs = errors_of(
        "[avoidance.groups]\nrobots = 1\nselector = \"fixed:0\"\n",
        &[],
    );
    assert_eq!(errs.len(), 1, "{errs:?}");
    assert_eq!(errs[0].key(), "avoidance.groups");
    assert_eq!((errs[0].line(), errs[0].column()), (Some(1), Some(1)));
    assert!(errs[0].message().contains("two brackets"), "{}", errs[0]);
}

#[test]
fn group_selectors_and_sizes_are_checked_against_the_world() {
    let text = format!(
        "[world]\nrobots = 9\n{TWO_GROUPS}[[avoidance.groups]]\nrobots = 1\nselector = \"population_mix:0.5\"\n"
    );
    let errs = errors_of(&text, &["avoidance.actions=[\"original\", \"x:1\"]"]);
    // The bad action hides the selector checks but not the size check.
    assert_eq!(errs.len(), 2, "{errs:#?}");
    assert_eq!(
        errs[0].to_string(),
        "x.toml:6:1: avoidance.groups: the groups hold 11 robots (6 + 4 + 1), more than \
         world.robots = 9; the group sizes must sum to at most the number of robots"
    );
    assert_eq!(errs[1].key(), "avoidance.actions");
    let errs = errors_of(
        &text.replace("robots = 9", "robots = 11"),
        &["avoidance.actions=[\"original\", \"original\", \"original\"]"],
    );
    let got: Vec<(String, usize)> = errs
        .iter()
        .map(|e| (e.key().to_string(), e.line().unwrap_or(0)))
        .collect();
    assert_eq!(
        got,
        vec![("avoidance.groups[3].selector".to_string(), 14)],
        "{errs:#?}"
    );
    assert!(
        errs[0].message().contains("needs exactly 2 actions"),
        "{}",
        errs[0]
    );
}

#[test]
fn groups_are_one_column_and_part_of_the_hash() {
    let base = Scenario::default();
    let s = load_str(TWO_GROUPS, "x.toml", &[]).expect("loads");
    let column = |s: &Scenario| {
        flat_params(s)
            .into_iter()
            .find(|(k, _)| k == "avoidance.groups")
            .map(|(_, v)| v)
    };
    assert_eq!(column(&base), Some(toml::Value::String("[]".into())));
    assert_eq!(
        column(&s),
        Some(toml::Value::String(
            "[{ robots = 6, selector = \"fixed:0\" }, { robots = 4, selector = \"random\" }]"
                .into()
        ))
    );
    // The column text is itself a valid override.
    let text = column(&s)
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap();
    let again = load_str(TWO_GROUPS, "x.toml", &[format!("avoidance.groups={text}")])
        .expect("column text as override");
    assert_eq!(again, s);
    let mut no_groups = s.clone();
    no_groups.avoidance.groups.clear();
    assert_ne!(scenario_hash(&s), scenario_hash(&no_groups));
    let mut other = s.clone();
    other.avoidance.groups[1].robots = 5;
    assert_ne!(scenario_hash(&s), scenario_hash(&other));
    assert_ne!(run_id(&s), run_id(&other));
    // Without groups the canonical text is what it was before groups existed.
    assert!(!canonical_text(&base, true).contains("groups"));
    assert!(canonical_text(&s, false).contains("[[avoidance.groups]]"));
}

/// `foraging.method_clock` at its default is left out of the canonical
/// text, so arena scenarios keep the hashes and run ids they had before the
/// key existed; `"facing"` names another configuration. The runs table
/// carries the key either way.
#[test]
fn the_method_clock_at_its_default_keeps_the_arena_hash() {
    let start = load_str("[foraging]\n", "a.toml", &[]).unwrap();
    let written = load_str("[foraging]\nmethod_clock = \"start\"\n", "a.toml", &[]).unwrap();
    let facing = load_str("[foraging]\nmethod_clock = \"facing\"\n", "a.toml", &[]).unwrap();
    assert_eq!(start, written);
    assert_eq!(
        facing.foraging().map(|f| f.method_clock),
        Some(MethodClock::Facing)
    );
    assert!(!canonical_text(&start, true).contains("method_clock"));
    assert!(canonical_text(&facing, false).contains("method_clock = \"facing\""));
    assert_ne!(scenario_hash(&start), scenario_hash(&facing));
    assert_ne!(run_id(&start), run_id(&facing));
    let column = |s: &Scenario| {
        flat_params(s)
            .into_iter()
            .find(|(k, _)| k == "foraging.method_clock")
            .map(|(_, v)| v)
    };
    assert_eq!(column(&start), Some(toml::Value::String("start".into())));
    assert_eq!(column(&facing), Some(toml::Value::String("facing".into())));
}

#[test]
fn groups_cannot_be_swept_but_are_kept_by_sweeps() {
    let text = format!(
        "{TWO_GROUPS}[sweep]\n\"avoidance.groups\" = [[], [{{ robots = 1, selector = \"random\" }}]]\n"
    );
    let errs = errors_of(&text, &[]);
    assert_eq!(errs.len(), 1, "{errs:#?}");
    assert_eq!(errs[0].key(), "sweep.\"avoidance.groups\"");
    assert!(errs[0].message().contains("cannot be swept"), "{}", errs[0]);
    let s = load_str(TWO_GROUPS, "x.toml", &[]).expect("loads");
    let t = with_value(&s, "world.robots", &toml::Value::Integer(12)).expect("applies");
    assert_eq!(t.avoidance.groups, s.avoidance.groups);
    let errs = with_value(&s, "world.robots", &toml::Value::Integer(9))
        .expect_err("fewer robots than grouped")
        .0;
    assert_eq!(errs[0].key(), "avoidance.groups", "{errs:?}");
    let text = format!("{TWO_GROUPS}[sweep]\n\"world.robots\" = [10, 8]\n");
    let errs = errors_of(&text, &[]);
    assert_eq!(errs.len(), 1, "{errs:#?}");
    assert!(
        errs[0]
            .message()
            .starts_with("with this value, avoidance.groups:"),
        "{}",
        errs[0]
    );
}

#[test]
fn learning_choice_errors_list_allowed_values() {
    let errs = errors_of("[learning]\nreward = \"ie\"\na0 = \"mean\"\n", &[]);
    let lines: Vec<String> = errs.iter().map(|e| e.to_string()).collect();
    assert_eq!(
        lines,
        vec![
            "x.toml:2:1: learning.reward: expected one of \"ei\", \"aei\", got \"ie\"",
            "x.toml:3:1: learning.a0: expected one of \"zero\", \"same\", \"avg_time\", \
             \"avg_actions\", \"min_actions\", \"max_actions\", got \"mean\"",
        ]
    );
}

/// The typed keys hold what their parsers made of the text, once: the
/// action set as methods, the selectors resolved against it and `[learning]`,
/// the reward and A0 estimator as enums.
#[test]
fn typed_keys_are_parsed_into_their_types() {
    use crate::avoidance::Method;
    use crate::learning::{A0Estimator, RewardKind, Selector};
    let s = builtin(&set(&[
        r#"avoidance.actions=["best_evade:2", " repel", "original"]"#,
        "avoidance.selector=q_learning",
        r#"avoidance.groups=[{robots=3, selector="individual_mix:0.2,0.3,0.5"}]"#,
        "learning.alpha=0.25",
        "learning.reward=aei",
        "learning.a0=min_actions",
    ]))
    .expect("loads");
    assert_eq!(
        s.avoidance.actions,
        vec![
            Method::BestEvade { duration: 2.0 },
            Method::Repel { duration: 0.02 },
            Method::Original
        ]
    );
    assert_eq!(
        *s.avoidance.selector.selector(),
        Selector::QLearning {
            alpha: 0.25,
            epsilon: 0.02
        }
    );
    assert_eq!(
        *s.avoidance.groups[0].selector.selector(),
        Selector::IndividualMix(vec![0.2, 0.3, 0.5])
    );
    assert_eq!(s.learning.reward, RewardKind::Aei);
    assert_eq!(s.learning.a0, A0Estimator::MinActions);
    // A sweep value of a learning parameter re-resolves the selector.
    let t = with_value(&s, "learning.alpha", &toml::Value::Float(0.5)).expect("applies");
    assert_eq!(
        *t.avoidance.selector.selector(),
        Selector::QLearning {
            alpha: 0.5,
            epsilon: 0.02
        }
    );
}

/// Each closed set is spelled once: every name in its table parses back to
/// itself and is in the allowed list that errors and `broth defaults` print.
#[test]
fn closed_sets_use_their_name_tables() {
    use crate::learning::{A0Estimator, RewardKind};
    let allowed = |key: &str| spec::find(key).expect("a key").allowed();
    for (i, name) in A0Estimator::NAMES.iter().enumerate() {
        assert_eq!(A0Estimator::parse(name), Ok(A0Estimator::ALL[i]));
        assert_eq!(A0Estimator::ALL[i].name(), *name);
        assert!(allowed("learning.a0").contains(&format!("\"{name}\"")));
    }
    for (i, name) in RewardKind::NAMES.iter().enumerate() {
        assert_eq!(RewardKind::parse(name), Ok(RewardKind::ALL[i]));
        assert!(allowed("learning.reward").contains(&format!("\"{name}\"")));
    }
    let methods = allowed("avoidance.actions");
    for m in [
        "repel",
        "noise",
        "aggression",
        "best_evade",
        "original",
        "dynamic_window",
    ] {
        let parsed = crate::avoidance::Method::parse(m).expect("a method name");
        assert_eq!(parsed.name(), m);
        assert_eq!(
            crate::avoidance::Method::parse(&parsed.canonical()),
            Ok(parsed)
        );
        assert!(methods.contains(m), "{methods}");
    }
    let selectors = allowed("avoidance.selector");
    for s in [
        "fixed:0",
        "random",
        "individual_mix:0.5",
        "population_mix:0.5",
        "q_learning",
        "ctql",
        "ei_adaptation",
        "ei_learning",
    ] {
        let name = s.split(':').next().unwrap_or(s);
        assert!(selectors.contains(name), "{selectors}");
        assert!(crate::learning::Selector::parse(s, 2).is_ok(), "{s}");
    }
    assert!(defaults_toml().contains(&crate::avoidance::allowed()));
    assert!(defaults_toml().contains(&crate::learning::allowed()));
}

/// Everything that could stop a run from being built is refused by
/// validation, with the key and what is allowed: groups holding more robots
/// than the world, and worlds whose layout does not fit.
#[test]
fn validation_refuses_what_the_simulation_could_not_build() {
    let cases: [(&[&str], &str, &str); 5] = [
        (
            &[
                "world.robots=5",
                r#"avoidance.groups=[{robots=4, selector="fixed:0"}, {robots=2, selector="random"}]"#,
            ],
            "avoidance.groups",
            "the groups hold 6 robots (4 + 2), more than world.robots = 5",
        ),
        (&["world.robots=5000"], "world", "5000 robots do not fit"),
        (&["world.buckets=5000"], "world", "storage spots"),
        (&["world.width=30"], "world", "the map is too narrow"),
        (
            &["world.robot_radius=9"],
            "world",
            "less than a robot's diameter",
        ),
    ];
    for (overrides, key, what) in cases {
        let errs = builtin(&set(overrides)).expect_err(what).0;
        assert_eq!(errs.len(), 1, "{errs:#?}");
        assert_eq!(errs[0].key(), key, "{}", errs[0]);
        assert!(errs[0].message().contains(what), "{}", errs[0]);
    }
}

/// `Simulation::new` has no error path: it returns a `Simulation`, not a
/// `Result`, for any validated scenario (this does not compile otherwise).
#[test]
fn simulation_new_cannot_fail() {
    let new: fn(&Scenario) -> crate::sim::Simulation = crate::sim::Simulation::new;
    let sim = new(&builtin(&set(&["duration=0.1"])).expect("loads"));
    assert_eq!(sim.core().scenario().duration, 0.1);
}
