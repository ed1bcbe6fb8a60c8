//! Fuzzing of the simulator's three readers of outside input: a configuration (TOML) into
//! [`Config`], a command line into the `montecarlo` binary, and a flight-software log into
//! [`fsw_log::replay`]. Whatever the input, the only outcomes are a value or a clear error:
//! never a panic (a panic inside a case fails it, and proptest shrinks it), never an abort, a
//! signal or a hang of the binary.
//!
//! The cases are drawn from `PROPTEST_RNG_SEED` (pinned by `scripts/test.sh`, so the suite runs
//! the same ones everywhere) and their number is each property's default or `PROPTEST_CASES`
//! (`scripts/soak.sh` runs many more from fresh seeds).

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use lander_sim::fsw_log::replay;
use lander_sim::{Config, ConfigError};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

/// Cases per property: `default`, or `PROPTEST_CASES` when set.
fn cases(default: u32) -> u32 {
    std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

fn repo_file(path: &str) -> String {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(path);
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

// ---------------------------------------------------------------------------------------------
// TOML documents

/// The default configuration as a TOML table: every section and key a real file can use.
fn default_table() -> toml::Table {
    toml::from_str(&Config::default().to_toml_string()).expect("the defaults parse")
}

/// Every section name and key of the real configuration, for random documents that hit them.
fn known_names() -> Vec<String> {
    fn walk(t: &toml::Table, out: &mut Vec<String>) {
        for (k, v) in t {
            out.push(k.clone());
            if let toml::Value::Table(sub) = v {
                walk(sub, out);
            }
        }
    }
    let mut out = Vec::new();
    walk(&default_table(), &mut out);
    out.sort();
    out.dedup();
    out
}

/// A key: a section or field of the real configuration, a plausible snake_case word, or any text
/// (quoted in the document).
fn key() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => proptest::sample::select(known_names()),
        2 => "[a-z_]{1,12}",
        1 => any::<String>().prop_map(|s| s.chars().take(16).collect()),
    ]
}

/// A float, with the values a parser or a check may mishandle overrepresented.
fn float() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => any::<f64>(),
        2 => -1e7f64..1e7,
        1 => proptest::sample::select(vec![
            0.0,
            -0.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MIN_POSITIVE,
            f64::MAX,
            f64::MIN,
            1e-300,
            -1.0,
            1.0,
        ]),
    ]
}

/// A TOML scalar of any type (string, integer, float, boolean, date-time).
fn scalar() -> impl Strategy<Value = toml::Value> {
    prop_oneof![
        float().prop_map(toml::Value::Float),
        any::<i64>().prop_map(toml::Value::Integer),
        proptest::sample::select(vec![0i64, 1, -1, 2, 1000, i64::MAX, i64::MIN])
            .prop_map(toml::Value::Integer),
        any::<bool>().prop_map(toml::Value::Boolean),
        ".{0,12}".prop_map(toml::Value::String),
        Just(toml::Value::Datetime("1979-05-27T07:32:00Z".parse().unwrap())),
    ]
}

/// A TOML value of any type, arrays and tables nested a few levels.
fn value() -> impl Strategy<Value = toml::Value> {
    scalar().prop_recursive(3, 24, 5, |inner| {
        prop_oneof![
            proptest::collection::vec(inner.clone(), 0..4).prop_map(toml::Value::Array),
            proptest::collection::btree_map(key(), inner, 0..5)
                .prop_map(|m| toml::Value::Table(m.into_iter().collect())),
        ]
    })
}

/// A random document: random sections (real or not) of random keys and values.
fn document() -> impl Strategy<Value = toml::Table> {
    proptest::collection::btree_map(key(), value(), 0..6).prop_map(|m| m.into_iter().collect())
}

/// One edit of a parsed document. `at` picks a key among all keys at all depths (modulo their
/// number), so the edits reach every section and field.
#[derive(Debug, Clone)]
enum Mutation {
    /// The key is removed.
    Drop { at: usize },
    /// The key is renamed (its value kept).
    Rename { at: usize, to: String },
    /// The value is replaced by one of any type.
    Retype { at: usize, to: toml::Value },
    /// The value is wrapped in a table under a new key (a field becomes a section).
    Nest { at: usize, under: String },
    /// The key and value move to the top level (a field leaves its section).
    Hoist { at: usize },
    /// A key with a value of any type is added in the key's table.
    Add { at: usize, key: String, value: toml::Value },
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let at = any::<usize>();
    prop_oneof![
        at.prop_map(|at| Mutation::Drop { at }),
        (at, key()).prop_map(|(at, to)| Mutation::Rename { at, to }),
        (at, value()).prop_map(|(at, to)| Mutation::Retype { at, to }),
        (at, key()).prop_map(|(at, under)| Mutation::Nest { at, under }),
        at.prop_map(|at| Mutation::Hoist { at }),
        (at, key(), value()).prop_map(|(at, key, value)| Mutation::Add { at, key, value }),
    ]
}

/// The path (keys from the top) of every key of `t`, depth first.
fn paths(t: &toml::Table) -> Vec<Vec<String>> {
    fn walk(t: &toml::Table, prefix: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
        for (k, v) in t {
            prefix.push(k.clone());
            out.push(prefix.clone());
            if let toml::Value::Table(sub) = v {
                walk(sub, prefix, out);
            }
            prefix.pop();
        }
    }
    let mut out = Vec::new();
    walk(t, &mut Vec::new(), &mut out);
    out
}

/// The table that holds the last key of `path`.
fn parent<'a>(t: &'a mut toml::Table, path: &[String]) -> &'a mut toml::Table {
    let mut t = t;
    for k in &path[..path.len() - 1] {
        t = t.get_mut(k).and_then(toml::Value::as_table_mut).expect("a path of paths()");
    }
    t
}

fn apply(doc: &mut toml::Table, m: &Mutation) {
    let all = paths(doc);
    let at = match m {
        Mutation::Drop { at }
        | Mutation::Rename { at, .. }
        | Mutation::Retype { at, .. }
        | Mutation::Nest { at, .. }
        | Mutation::Hoist { at }
        | Mutation::Add { at, .. } => *at,
    };
    if all.is_empty() {
        if let Mutation::Add { key, value, .. } = m {
            doc.insert(key.clone(), value.clone());
        }
        return;
    }
    let path = &all[at % all.len()];
    let last = path.last().unwrap().clone();
    let table = parent(doc, path);
    match m {
        Mutation::Drop { .. } => {
            table.remove(&last);
        }
        Mutation::Rename { to, .. } => {
            let v = table.remove(&last).unwrap();
            table.insert(to.clone(), v);
        }
        Mutation::Retype { to, .. } => {
            table.insert(last, to.clone());
        }
        Mutation::Nest { under, .. } => {
            let v = table.remove(&last).unwrap();
            let mut inner = toml::Table::new();
            inner.insert(last.clone(), v);
            table.insert(under.clone(), toml::Value::Table(inner));
        }
        Mutation::Hoist { .. } => {
            let v = table.remove(&last).unwrap();
            doc.insert(last, v);
        }
        Mutation::Add { key, value, .. } => {
            table.insert(key.clone(), value.clone());
        }
    }
}

/// A document's text, or `None` for a table that TOML cannot write (none of those are files).
fn text(doc: &toml::Table) -> Option<String> {
    toml::to_string(doc).ok()
}

/// A configuration read from any text is a validated configuration that writes and reads back
/// to itself, or an error with a message; both over the defaults and over the paper's rules
/// (the `--paper-rules` path of the binary).
fn check_config_text(text: &str) -> Result<(), TestCaseError> {
    for base in [Config::default(), Config::paper_rules()] {
        match Config::from_toml_str_over(&base, text) {
            Ok(cfg) => {
                prop_assert!(cfg.validate().is_ok());
                let back = Config::from_toml_str(&cfg.to_toml_string());
                prop_assert_eq!(back.as_ref(), Ok(&cfg), "the configuration reads back");
            }
            Err(e) => check_config_error(&e)?,
        }
    }
    Ok(())
}

/// An error says what is wrong: a non-empty message, each bound violation naming its field.
fn check_config_error(e: &ConfigError) -> Result<(), TestCaseError> {
    let msg = e.to_string();
    prop_assert!(msg.starts_with("invalid configuration: ") && msg.len() > 25, "{msg}");
    if let ConfigError::Invalid(violations) = e {
        prop_assert!(!violations.is_empty());
        for v in violations {
            prop_assert!(v.contains(" = ") && v.contains("must"), "no field and bound: {v}");
        }
    }
    Ok(())
}

/// The error for the wrong type of a known field names the field, over either base.
#[test]
fn a_field_of_the_wrong_type_is_named() {
    for (section, key, value) in [
        ("vehicle", "thrust", "\"high\""),
        ("control", "gamma", "[1, 2]"),
        ("phase_a", "flat", "3"),
        ("envelope", "v_r_min", "true"),
        ("integrator", "max_step", "{ a = 1 }"),
    ] {
        let text = format!("[{section}]\n{key} = {value}\n");
        for base in [Config::default(), Config::paper_rules()] {
            let e = Config::from_toml_str_over(&base, &text).unwrap_err().to_string();
            assert!(e.contains(key), "`{section}.{key}` not named: {e}");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(512), ..ProptestConfig::default() })]

    /// Random documents: random sections, keys and values of every type.
    #[test]
    fn a_random_document_is_a_configuration_or_an_error(doc in document()) {
        if let Some(text) = text(&doc) {
            check_config_text(&text)?;
        }
    }

    /// The real configurations (the defaults in full, the error budget's file) with keys dropped,
    /// renamed, retyped, nested, moved and added.
    #[test]
    fn a_mutated_real_configuration_is_a_configuration_or_an_error(
        budget in any::<bool>(),
        mutations in proptest::collection::vec(mutation(), 1..5),
    ) {
        let mut doc = if budget {
            toml::from_str(&repo_file("configs/error-budget.toml")).unwrap()
        } else {
            default_table()
        };
        for m in &mutations {
            apply(&mut doc, m);
        }
        if let Some(text) = text(&doc) {
            check_config_text(&text)?;
        }
    }

    /// The real file's text with characters deleted, inserted or replaced: mostly not TOML.
    #[test]
    fn an_edited_configuration_text_is_a_configuration_or_an_error(
        edits in proptest::collection::vec((any::<usize>(), 0usize..3, any::<char>()), 1..6),
    ) {
        let mut chars: Vec<char> = repo_file("configs/error-budget.toml").chars().collect();
        for (at, op, c) in edits {
            let i = at % (chars.len() + 1);
            match op {
                0 if i < chars.len() => { chars.remove(i); }
                1 => chars.insert(i, c),
                _ if i < chars.len() => chars[i] = c,
                _ => chars.push(c),
            }
        }
        check_config_text(&chars.into_iter().collect::<String>())?;
    }
}

// ---------------------------------------------------------------------------------------------
// The montecarlo command line

/// Longest a fuzzed invocation may take (it flies at most a few runs).
const CLI_TIMEOUT: Duration = Duration::from_secs(60);

fn scratch_dir() -> PathBuf {
    static N: AtomicUsize = AtomicUsize::new(0);
    let d = std::env::temp_dir().join(format!(
        "montecarlo-fuzz-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    std::fs::remove_dir_all(&d).ok();
    d
}

/// A number as an argument: what the options take and values at and past their bounds.
fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        (0u64..4).prop_map(|n| n.to_string()),
        any::<u64>().prop_map(|n| n.to_string()),
        any::<i64>().prop_map(|n| n.to_string()),
        float().prop_map(|x| x.to_string()),
        proptest::sample::select(vec![
            "-1",
            "0",
            "1e3",
            "nan",
            "NaN",
            "inf",
            "-inf",
            "1024",
            "1025",
            "18446744073709551616",
            "0x10",
            "",
        ])
        .prop_map(str::to_string),
    ]
}

/// Anything else: words, other options, stray separators (any characters but NUL, which no
/// command line can hold).
fn word() -> impl Strategy<Value = String> {
    prop_oneof![
        proptest::sample::select(vec!["--", "-", "=", "-x", "--unknown", "--run", "-h", "-V", "csv"])
            .prop_map(str::to_string),
        "[^\\x00]{0,10}",
    ]
}

/// One option of a fuzzed command line, with a value of the kind it takes most of the time and
/// of any kind else. `--runs` and `--out` are set by the harness (a few runs, a fresh
/// directory).
#[derive(Debug, Clone)]
enum Arg {
    /// An option and its value, as two arguments or as `--option=value`.
    Value(&'static str, String, bool),
    /// An option that takes no value.
    Switch(&'static str),
    /// `--config` with a file of the given text (a real configuration or a random one).
    ConfigFile(String),
    /// Anything else.
    Word(String),
}

fn cli_arg() -> impl Strategy<Value = Arg> {
    let small = |name: &'static str| {
        (prop_oneof![3 => (0u64..5).prop_map(|n| n.to_string()), 1 => number()], any::<bool>())
            .prop_map(move |(v, eq)| Arg::Value(name, v, eq))
    };
    let scale = |name: &'static str| {
        (
            prop_oneof![
                3 => (0.0f64..4.0).prop_map(|x| x.to_string()),
                1 => (0.0f64..1e3).prop_map(|x| x.to_string()),
                2 => number()
            ],
            any::<bool>(),
        )
            .prop_map(move |(v, eq)| Arg::Value(name, v, eq))
    };
    let config_text = prop_oneof![
        Just(repo_file("configs/error-budget.toml")),
        Just(Config::paper_rules().to_toml_string()),
        (any::<bool>(), proptest::collection::vec(mutation(), 1..3)).prop_map(|(budget, ms)| {
            let mut doc = if budget {
                toml::from_str(&repo_file("configs/error-budget.toml")).unwrap()
            } else {
                default_table()
            };
            for m in &ms {
                apply(&mut doc, m);
            }
            text(&doc).unwrap_or_default()
        }),
        document().prop_map(|d| text(&d).unwrap_or_default()),
        ".{0,40}",
    ];
    prop_oneof![
        2 => (any::<u64>().prop_map(|n| n.to_string()), any::<bool>())
            .prop_map(|(v, eq)| Arg::Value("--seed", v, eq)),
        2 => small("--threads"),
        2 => small("--run-index"),
        2 => scale("--dispersion-scale"),
        2 => scale("--error-scale"),
        1 => (prop_oneof![Just("csv".to_string()), Just("parquet".to_string()), word()], any::<bool>())
            .prop_map(|(v, eq)| Arg::Value("--format", v, eq)),
        4 => proptest::sample::select(vec![
            "--fsw-log",
            "--quiet",
            "--paper-rules",
            "--print-config",
            "--optimality",
            "--resume",
        ])
        .prop_map(Arg::Switch),
        3 => config_text.prop_map(Arg::ConfigFile),
        1 => proptest::sample::select(vec!["--help", "--version", "--runs", "--out", "--config"]).prop_map(Arg::Switch),
        1 => word().prop_map(Arg::Word),
    ]
}

/// A run count: a few runs, or values that must be refused.
fn run_count() -> impl Strategy<Value = String> {
    prop_oneof![
        6 => (1u64..4).prop_map(|n| n.to_string()),
        1 => proptest::sample::select(vec!["0", "-1", "1000000001", "1e2", "x", ""]).prop_map(str::to_string),
    ]
}

/// Runs the binary with `args`; the exit code, or the reason it has none. Kills it at `timeout`.
fn run_binary(args: &[String], timeout: Duration) -> Result<(i32, String), String> {
    let mut child = Command::new(env!("CARGO_BIN_EXE_montecarlo"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| format!("spawn: {e}"))?;
    let mut stderr = child.stderr.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        stderr.read_to_string(&mut s).ok();
        s
    });
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().map_err(|e| e.to_string())? {
            break status;
        }
        if start.elapsed() > timeout {
            child.kill().ok();
            child.wait().ok();
            return Err(format!("still running after {timeout:?}"));
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let err = reader.join().unwrap();
    match status.code() {
        Some(code) => Ok((code, err)),
        None => Err(format!("killed by a signal ({status:?}); stderr: {err}")),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(32), ..ProptestConfig::default() })]

    /// Any command line (the options with values of their kind and of any other, repeated, in
    /// any order, configuration files of any content, stray words) exits 0 or 2 within the
    /// timeout, and a 2 says why on stderr: never 101 (a panic), an abort, a signal or a hang.
    /// A campaign that ran is then resumed with the same arguments (a no-op, or exit 2 naming
    /// what differs from its manifest).
    #[test]
    fn any_command_line_exits_0_or_2(
        args in proptest::collection::vec(cli_arg(), 0..6),
        repeats in proptest::bool::weighted(0.25),
        runs in run_count(),
    ) {
        // An option given twice is refused by the parser: allowed a quarter of the time, so that
        // most command lines reach the simulator.
        let mut seen = std::collections::HashSet::new();
        let args: Vec<&Arg> = args
            .iter()
            .filter(|a| repeats || match a {
                Arg::Value(f, ..) | Arg::Switch(f) => seen.insert(*f),
                Arg::ConfigFile(_) => seen.insert("--config"),
                Arg::Word(_) => true,
            })
            .collect();
        let dir = scratch_dir();
        std::fs::create_dir_all(&dir).unwrap();
        let out = dir.join("out").to_string_lossy().into_owned();
        let mut argv: Vec<String> = Vec::new();
        for (i, a) in args.iter().enumerate() {
            match a {
                Arg::Value(f, v, true) => argv.push(format!("{f}={v}")),
                Arg::Value(f, v, false) => argv.extend([f.to_string(), v.clone()]),
                Arg::Switch(f) => argv.push(f.to_string()),
                Arg::ConfigFile(t) => {
                    let path = dir.join(format!("config-{i}.toml"));
                    std::fs::write(&path, t).unwrap();
                    argv.extend(["--config".to_string(), path.to_string_lossy().into_owned()]);
                }
                Arg::Word(w) => argv.push(w.clone()),
            }
        }
        argv.extend(["--runs".to_string(), runs, "--out".to_string(), out.clone()]);
        let mut resumed = argv.clone();
        resumed.push("--resume".to_string());
        let first = run_binary(&argv, CLI_TIMEOUT);
        let second = match first {
            Ok((0, _)) if Path::new(&out).join("manifest.json").is_file() => Some(run_binary(&resumed, CLI_TIMEOUT)),
            _ => None,
        };
        std::fs::remove_dir_all(&dir).ok();
        for (argv, result) in [(&argv, Some(first)), (&resumed, second)] {
            let Some(result) = result else { continue };
            let (code, stderr) = result.map_err(|e| TestCaseError::fail(format!("{argv:?}: {e}")))?;
            prop_assert!(code == 0 || code == 2, "{:?}: exit {}; stderr: {}", argv, code, stderr);
            if code == 2 {
                prop_assert!(!stderr.trim().is_empty(), "{:?}: exit 2 with no message", argv);
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Flight-software logs

fn log_7() -> String {
    repo_file("tests/data/fsw_log_7.csv")
}

/// A line edit of a log.
#[derive(Debug, Clone)]
enum LineEdit {
    /// The line is removed.
    Drop { at: usize },
    /// The line is repeated.
    Repeat { at: usize },
    /// Two lines change places.
    Swap { at: usize, with: usize },
    /// One cell of the line is replaced.
    Cell { at: usize, cell: usize, to: String },
    /// The line is cut after `len` bytes (at a character boundary).
    Truncate { at: usize, len: usize },
}

fn log_cell() -> impl Strategy<Value = String> {
    prop_oneof![
        float().prop_map(|x| x.to_string()),
        any::<i64>().prop_map(|n| n.to_string()),
        proptest::sample::select(vec![
            "",
            "0",
            "1",
            "2",
            "nan",
            "inf",
            "-inf",
            "1e400",
            "phase_a",
            "phase_b",
            "control",
            "accelerometer",
            "on",
            "off",
            "#param",
            ",",
        ])
        .prop_map(str::to_string),
        ".{0,8}",
    ]
}

fn line_edit() -> impl Strategy<Value = LineEdit> {
    let at = any::<usize>();
    prop_oneof![
        1 => at.prop_map(|at| LineEdit::Drop { at }),
        1 => at.prop_map(|at| LineEdit::Repeat { at }),
        1 => (at, any::<usize>()).prop_map(|(at, with)| LineEdit::Swap { at, with }),
        4 => (at, any::<usize>(), log_cell()).prop_map(|(at, cell, to)| LineEdit::Cell { at, cell, to }),
        1 => (at, 0usize..200).prop_map(|(at, len)| LineEdit::Truncate { at, len }),
    ]
}

/// `at` picks a line: half the time one of the first 60 (the parameters, the header and the
/// first calls), else any.
fn pick(at: usize, n: usize) -> usize {
    if at.is_multiple_of(2) { (at / 2) % n.min(60) } else { (at / 2) % n }
}

/// Applies `e`; the last line index it touched.
fn edit_lines(lines: &mut Vec<String>, e: &LineEdit) -> usize {
    let n = lines.len();
    match e {
        LineEdit::Drop { at } => {
            let i = pick(*at, n);
            lines.remove(i);
            i
        }
        LineEdit::Repeat { at } => {
            let i = pick(*at, n);
            let l = lines[i].clone();
            lines.insert(i, l);
            i + 1
        }
        LineEdit::Swap { at, with } => {
            let (i, j) = (pick(*at, n), pick(*with, n));
            lines.swap(i, j);
            i.max(j)
        }
        LineEdit::Cell { at, cell, to } => {
            let i = pick(*at, n);
            let mut cells: Vec<String> = lines[i].split(',').map(str::to_string).collect();
            let c = cell % cells.len();
            cells[c] = to.clone();
            lines[i] = cells.join(",");
            i
        }
        LineEdit::Truncate { at, len } => {
            let i = pick(*at, n);
            let mut cut = (*len).min(lines[i].len());
            while !lines[i].is_char_boundary(cut) {
                cut -= 1;
            }
            lines[i].truncate(cut);
            i
        }
    }
}

/// The replay of a log ends in a summary or an error with a message.
fn check_replay(text: &str) -> Result<(), TestCaseError> {
    match replay(text) {
        Ok(summary) => prop_assert!(summary.params > 0),
        Err(e) => prop_assert!(!e.trim().is_empty()),
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(256), ..ProptestConfig::default() })]

    /// Any bytes (read as text the way a file reader would, invalid UTF-8 replaced), alone or
    /// after the parameters and header of a real log (so that they reach the calls' reader).
    #[test]
    fn random_bytes_replay_to_a_summary_or_an_error(
        after_header in any::<bool>(),
        bytes in proptest::collection::vec(any::<u8>(), 0..512),
    ) {
        let mut text = String::new();
        if after_header {
            for line in log_7().lines() {
                text.push_str(line);
                text.push('\n');
                if !line.starts_with('#') {
                    break;
                }
            }
        }
        text.push_str(&String::from_utf8_lossy(&bytes));
        check_replay(&text)?;
    }

    /// A committed log (run 7 of the paper's campaign, format 1, or run 3 of the error budget,
    /// format 2) with a few lines dropped, repeated, swapped, cut or with a cell replaced. The
    /// log is cut a few calls after the last edited line: a replay stops at the first line that
    /// differs, and the calls after the edits are where a changed state would show.
    #[test]
    fn a_mutated_log_replays_to_a_summary_or_an_error(
        budget in any::<bool>(),
        edits in proptest::collection::vec(line_edit(), 1..4),
        tail in 1usize..40,
    ) {
        let text = if budget { repo_file("tests/data/fsw_log_budget_3.csv") } else { log_7() };
        let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
        let mut last = 0;
        for e in &edits {
            last = last.max(edit_lines(&mut lines, e));
        }
        let header = lines.iter().position(|l| !l.starts_with('#')).unwrap_or(0);
        lines.truncate((last.max(header) + tail).min(lines.len()));
        check_replay(&(lines.join("\n") + "\n"))?;
    }
}

/// The unedited log replays (the mutations start from a log that is good).
#[test]
fn the_committed_log_replays() {
    let summary = replay(&log_7()).unwrap();
    assert_eq!(
        summary.calls.iter().sum::<usize>(),
        log_7().lines().filter(|l| !l.starts_with('#')).count() - 1
    );
}
