//! The docs say only what the code does. Over README.md, `docs/` (its
//! history left out: it says what was) and the mission file's comments:
//! every relative link resolves; every repository path in backticks
//! exists; every mission-file key named (`--set KEY=`, `section.key`)
//! is in the mission file's schema; every `sffr|plant|flight|ground`
//! subcommand and `--flag` quoted is in that binary's command tree (its
//! `--help`); every `cargo bench|test --bench|--test NAME` names a target;
//! every Rust block is an excerpt of the file its first line names.

use crate::common::*;
use regex::Regex;
use std::collections::{BTreeSet, HashMap};
use std::path::{Path, PathBuf};
use std::sync::LazyLock;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The pages checked: README.md and docs/**/*.md, history left out.
fn pages() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() && p.file_name().is_some_and(|n| n != "history") {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "md") && p.file_name().is_some_and(|n| n != "history.md") {
                out.push(p);
            }
        }
    }
    let mut out = vec![root().join("README.md")];
    walk(&root().join("docs"), &mut out);
    out.sort();
    out
}

/// `docs/history.md` and `docs/history/**/*.md`.
fn history_pages() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "md") {
                out.push(p);
            }
        }
    }
    let mut out = vec![root().join("docs/history.md")];
    walk(&root().join("docs/history"), &mut out);
    out
}

/// One page's text cut into what the checks read.
struct Page<'a> {
    /// Repository-relative, for the messages.
    name: &'a str,
    /// Relative links resolve from here.
    dir: PathBuf,
    text: &'a str,
}

/// What a check found, and how many items it checked.
#[derive(Default)]
struct Found {
    checked: BTreeSet<String>,
    problems: Vec<String>,
}

impl Found {
    fn item(&mut self, page: &Page, what: &str, ok: Result<(), String>) {
        self.checked.insert(format!("{}: {what}", page.name));
        if let Err(e) = ok {
            self.problems.push(format!("{}: {e}", page.name));
        }
    }
}

static FENCE: LazyLock<Regex> = LazyLock::new(|| Regex::new(r"(?ms)^```([a-z]*)[^\n]*\n(.*?)^```").unwrap());
static INLINE: LazyLock<Regex> = LazyLock::new(|| Regex::new(r"`([^`\n]+)`").unwrap());
static LINK: LazyLock<Regex> = LazyLock::new(|| Regex::new(r"\]\(([^)\s]+)\)").unwrap());
static KEY: LazyLock<Regex> = LazyLock::new(|| {
    Regex::new(
        r"(?:^|[\s`'(\[=,])((?:mission|robot|plant|actuators|target|flight|control|estimator|sine|capture|runtime|link|laws|profiles)(?:\.[A-Za-z0-9_-]+)+)",
    )
    .unwrap()
});
static FILE_LIKE: LazyLock<Regex> =
    LazyLock::new(|| Regex::new(r"\.(json|toml|md|rs|csv|mcap|png|gif|py|txt|html|log|jsonl)$").unwrap());

/// Fenced blocks (language, body) and the inline code spans outside them.
fn code(text: &str) -> (Vec<(String, String)>, Vec<String>) {
    let blocks = FENCE.captures_iter(text).map(|c| (c[1].to_string(), c[2].to_string())).collect();
    let prose = FENCE.replace_all(text, "");
    let spans = INLINE.captures_iter(&prose).map(|c| c[1].to_string()).collect();
    (blocks, spans)
}

fn links(p: &Page, f: &mut Found) {
    let prose = FENCE.replace_all(p.text, "");
    for c in LINK.captures_iter(&prose) {
        let target = &c[1];
        if target.contains("://") || target.starts_with('#') || target.starts_with("mailto:") {
            continue;
        }
        let file = target.split('#').next().unwrap_or(target);
        let exists = p.dir.join(file).exists();
        f.item(
            p,
            &format!("link {target}"),
            if exists { Ok(()) } else { Err(format!("link ({target}) resolves to nothing")) },
        );
    }
}

/// The repository's top-level folders and files a backticked path starts with.
const ROOTS: [&str; 16] = [
    "msgs/",
    "dynamics/",
    "reference/",
    "runtime/",
    "plant/",
    "flight/",
    "ground/",
    "src/",
    "tests/",
    "docs/",
    "robots/",
    "examples/",
    "benches/",
    "fuzz/",
    ".ci/",
    "workspace-hack/",
];

fn paths(p: &Page, spans: &[String], f: &mut Found) {
    for span in spans {
        for word in span.split_whitespace() {
            let w = word.trim_matches(|c: char| ",.;:()'\"".contains(c));
            let w = w.split("::").next().unwrap_or(w);
            let w = w.split_once(':').map_or(w, |(a, _)| a);
            if !ROOTS.iter().any(|r| w.starts_with(r))
                || w.contains(['<', '>', '*', '{', '$', '…'])
                || w.contains("NAME")
            {
                continue;
            }
            let ok = root().join(w).exists();
            f.item(
                p,
                &format!("path {w}"),
                if ok { Ok(()) } else { Err(format!("`{w}` is no file or folder of the repository")) },
            );
        }
    }
}

/// Every dotted key of the mission file: its tables and their keys, and
/// the built-in defaults' (a key may be left out of the file).
fn schema() -> &'static BTreeSet<String> {
    static KEYS: LazyLock<BTreeSet<String>> = LazyLock::new(|| {
        fn flatten(prefix: &str, v: &serde_json::Value, out: &mut BTreeSet<String>) {
            if let Some(m) = v.as_object() {
                for (k, x) in m {
                    let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                    flatten(&key, x, out);
                    out.insert(key);
                }
            }
        }
        let mut out = BTreeSet::new();
        let file: toml::Table = std::fs::read_to_string(root().join("launch.toml")).unwrap().parse().unwrap();
        flatten("", &serde_json::to_value(file).unwrap(), &mut out);
        flatten("", &serde_json::to_value(msgs::LaunchConfig::default()).unwrap(), &mut out);
        out
    });
    &KEYS
}

fn keys_in(p: &Page, text: &str, f: &mut Found) {
    for c in KEY.captures_iter(text) {
        let key = c[1].trim_end_matches(['.', '-']);
        if FILE_LIKE.is_match(key) || key.contains("NAME") {
            continue;
        }
        let ok = schema().contains(key);
        f.item(
            p,
            &format!("key {key}"),
            if ok { Ok(()) } else { Err(format!("`{key}` is no key of the mission file")) },
        );
    }
}

/// A (sub)command's subcommands and its `--help` text.
type Help = (Vec<String>, String);

/// A binary's `--help` for a subcommand path: its subcommands and its text.
fn help(bin_name: &str, path: &[String]) -> Option<Help> {
    static CACHE: LazyLock<std::sync::Mutex<HashMap<String, Option<Help>>>> = LazyLock::new(Default::default);
    let id = format!("{bin_name} {}", path.join(" "));
    if let Some(h) = CACHE.lock().unwrap().get(&id) {
        return h.clone();
    }
    let mut c = if bin_name == "sffr" { sffr() } else { bin(bin_name) };
    let out = c.args(path).arg("--help").output().unwrap();
    let h = out.status.success().then(|| {
        let text = String::from_utf8_lossy(&out.stdout).to_string();
        let subs = text
            .split("Commands:\n")
            .nth(1)
            .map(|s| {
                s.lines()
                    .take_while(|l| l.starts_with("  "))
                    .filter_map(|l| l.split_whitespace().next())
                    .filter(|w| !w.is_empty())
                    .map(|w| w.trim_end_matches(',').to_string())
                    .collect()
            })
            .unwrap_or_default();
        (subs, text)
    });
    CACHE.lock().unwrap().insert(id, h.clone());
    h
}

/// The invocations in one command line: (binary, its words), split at
/// pipes, `&&`, `;`, comments and redirections; `a | b | c` after a
/// binary's subcommand are its other subcommands.
fn invocations(line: &str) -> Vec<(String, Vec<String>)> {
    let line = line.split(" #").next().unwrap_or(line).replace("\\|", "|");
    let tokens: Vec<&str> = line.split_whitespace().collect();
    let mut out: Vec<(String, Vec<String>)> = Vec::new();
    let mut i = 0;
    while i < tokens.len() {
        let t = tokens[i];
        let name = t.rsplit('/').next().unwrap_or(t);
        let package_arg = i > 0 && ["-p", "--package", "--test-package", "--bin", "--exclude"].contains(&tokens[i - 1]);
        let is_bin = ["sffr", "plant", "flight", "ground"].contains(&name)
            && (t == name || t.contains("target/release/") || t.contains("target/debug/"))
            && !package_arg;
        let cargo_run = t == "cargo" && tokens.get(i + 1) == Some(&"run");
        if !is_bin && !cargo_run {
            i += 1;
            continue;
        }
        let picked =
            tokens[i..].windows(2).take_while(|w| w[0] != "--").find(|w| w[0] == "-p" || w[0] == "--bin").map(|w| w[1]);
        let bin_name = if cargo_run { picked.unwrap_or("sffr") } else { name };
        if cargo_run {
            match tokens[i..].iter().position(|w| *w == "--") {
                Some(k) => i += k,
                None => break,
            }
        }
        let mut words = Vec::new();
        i += 1;
        while i < tokens.len() && !["|", "||", "&&", ";", "&", ">", "2>", "<"].contains(&tokens[i]) {
            words.push(tokens[i].to_string());
            i += 1;
        }
        let alternates = words.len() == 1;
        out.push((bin_name.to_string(), words));
        while alternates
            && tokens.get(i) == Some(&"|")
            && tokens.get(i + 1).is_some_and(|w| w.chars().all(|c| c.is_ascii_lowercase() || c == '-'))
        {
            out.push((bin_name.to_string(), vec![tokens[i + 1].to_string()]));
            i += 2;
        }
    }
    out
}

fn command(p: &Page, bin_name: &str, words: &[String], f: &mut Found) {
    let word = |w: &&String| {
        w.starts_with(|c: char| c.is_ascii_lowercase()) && w.chars().all(|c| c.is_ascii_lowercase() || c == '-')
    };
    let Some(first) = words.first().filter(word) else {
        return;
    };
    let mut path = vec![first.clone()];
    let what = format!("command {bin_name} {first}");
    let Some(mut h) = help(bin_name, &path) else {
        f.item(p, &what, Err(format!("`{bin_name} {first}`: {bin_name} has no subcommand {first}")));
        return;
    };
    f.item(p, &what, Ok(()));
    for w in &words[1..] {
        if w.starts_with("--") {
            let flag = w.split('=').next().unwrap_or(w);
            let ok = h.1.contains(&format!("{flag} "))
                || h.1.contains(&format!("{flag}\n"))
                || h.1.contains(&format!("{flag}="))
                || h.1.contains(&format!("{flag},"));
            let msg = format!("`{bin_name} {}` has no flag {flag}", path.join(" "));
            f.item(p, &format!("flag {bin_name} {} {flag}", path.join(" ")), if ok { Ok(()) } else { Err(msg) });
        } else if h.0.contains(w) {
            path.push(w.clone());
            match help(bin_name, &path) {
                Some(next) => h = next,
                None => return,
            }
        }
    }
}

/// `cargo bench|test [-p CRATE] --bench|--test NAME`: NAME is a target of CRATE.
fn cargo_target(p: &Page, line: &str, f: &mut Found) {
    let t: Vec<&str> = line.split_whitespace().collect();
    if t.len() < 2 || t[0] != "cargo" || !["bench", "test"].contains(&t[1]) {
        return;
    }
    let krate = t.windows(2).find(|w| w[0] == "-p").map_or(".", |w| w[1]);
    for w in t.windows(2).filter(|w| w[0] == "--bench" || w[0] == "--test") {
        let dir = root().join(krate).join(if w[0] == "--bench" { "benches" } else { "tests" });
        let ok = dir.join(format!("{}.rs", w[1])).is_file() || dir.join(w[1]).join("main.rs").is_file();
        let msg = format!("`{line}`: package {krate} has no {} target {}", &w[0][2..], w[1]);
        f.item(p, &format!("target {krate} {}", w[1]), if ok { Ok(()) } else { Err(msg) });
    }
}

fn commands(p: &Page, blocks: &[(String, String)], spans: &[String], f: &mut Found) {
    // An inline span is a command only when it starts as one and reads as
    // none of the quoted messages ("flight restart policy spent: …").
    let starts_as_command = |s: &&String| {
        let first = s.split_whitespace().next().unwrap_or("");
        if s.contains(": ") {
            return false;
        }
        ["sffr", "plant", "flight", "ground", "cargo"].contains(&first.rsplit('/').next().unwrap_or(first))
    };
    let lines = blocks
        .iter()
        .filter(|(lang, _)| lang == "sh" || lang == "bash" || lang.is_empty())
        .flat_map(|(_, body)| body.lines().map(str::to_string))
        .chain(spans.iter().filter(starts_as_command).cloned());
    for line in lines {
        cargo_target(p, line.trim(), f);
        for (bin_name, words) in invocations(&line) {
            command(p, &bin_name, &words, f);
        }
    }
}

/// A Rust block is an excerpt: its first line `// PATH`, the rest the
/// file's lines (`...` between the parts it leaves out).
fn rust_blocks(p: &Page, blocks: &[(String, String)], f: &mut Found) {
    for (i, (_, body)) in blocks.iter().filter(|(lang, _)| lang == "rust").enumerate() {
        let what = format!("rust block {}", i + 1);
        let mut lines = body.lines();
        let named = lines.next().and_then(|l| l.strip_prefix("// ")).map(str::trim);
        let Some(file) = named.and_then(|n| std::fs::read_to_string(root().join(n)).ok()) else {
            f.item(
                p,
                &what,
                Err(format!("Rust block {} names no file of the repository on its first line (`// path`)", i + 1)),
            );
            continue;
        };
        let file: Vec<&str> = file.lines().map(str::trim_end).collect();
        let rest: Vec<&str> = lines.map(str::trim_end).collect();
        let bad = rest
            .split(|l| l.trim() == "...")
            .filter(|c| !c.is_empty())
            .find(|c| !file.windows(c.len()).any(|w| w == *c));
        let ok = match bad {
            None => Ok(()),
            Some(c) => Err(format!(
                "Rust block {} is not an excerpt of {}: from `{}`",
                i + 1,
                named.unwrap_or("?"),
                c[0].trim()
            )),
        };
        f.item(p, &what, ok);
    }
}

static PLANNED: LazyLock<Regex> =
    LazyLock::new(|| Regex::new(r"(?s)<!-- planned:.*?-->.*?<!-- planned end -->").unwrap());

/// Every check over one page. A design not yet built stands between
/// `<!-- planned: … -->` and `<!-- planned end -->`: its links and paths
/// are checked, its keys, commands and code blocks are not today's.
fn check_page(p: &Page, f: &mut Found) {
    links(p, f);
    let today = PLANNED.replace_all(p.text, "");
    let (blocks, spans) = code(&today);
    paths(p, &spans, f);
    for s in &spans {
        keys_in(p, s, f);
    }
    for (lang, body) in &blocks {
        if lang != "text" {
            keys_in(p, body, f);
        }
    }
    commands(p, &blocks, &spans, f);
    rust_blocks(p, &blocks, f);
}

/// The mission file's comments name only keys it has.
fn check_mission_file_comments(f: &mut Found) {
    let text = std::fs::read_to_string(root().join("launch.toml")).unwrap();
    let p = Page { name: "launch.toml", dir: root().to_path_buf(), text: "" };
    for line in text.lines() {
        if let Some((_, comment)) = line.split_once('#') {
            keys_in(&p, comment, f);
        }
    }
}

fn tally(f: &Found) -> String {
    let mut kinds: std::collections::BTreeMap<&str, usize> = Default::default();
    for c in &f.checked {
        let kind = c.split(": ").nth(1).and_then(|w| w.split(' ').next()).unwrap_or("?");
        *kinds.entry(kind).or_default() += 1;
    }
    kinds.iter().map(|(k, n)| format!("{k} {n}")).collect::<Vec<_>>().join(", ")
}

#[test]
fn every_link_path_key_command_and_rust_block_in_the_docs_is_the_codes() {
    let mut f = Found::default();
    for path in pages() {
        let text = std::fs::read_to_string(&path).unwrap();
        let name = path.strip_prefix(root()).unwrap().display().to_string();
        check_page(&Page { name: &name, dir: path.parent().unwrap().to_path_buf(), text: &text }, &mut f);
    }
    check_mission_file_comments(&mut f);
    // History says what was, but its links must still lead somewhere.
    for path in history_pages() {
        let text = std::fs::read_to_string(&path).unwrap();
        let name = path.strip_prefix(root()).unwrap().display().to_string();
        links(&Page { name: &name, dir: path.parent().unwrap().to_path_buf(), text: &text }, &mut f);
    }
    eprintln!("docs check: {} pages; checked {}", pages().len(), tally(&f));
    assert!(f.problems.is_empty(), "{} problems in the docs:\n{}", f.problems.len(), f.problems.join("\n"));
}

#[test]
fn each_kind_of_wrong_doc_is_caught() {
    let text = "See [gone](nowhere.md) and `flight/src/target_fit.rs`.\n\
                Set `control.rate_hz` or `--set mission.nope=1`; `flight.rate_hz` is right.\n\
                Run `sffr simulate` and `sffr sim --no-such-flag`; `ground monitor \\| record \\| nonesuch`.\n\
                ```sh\ncargo bench -p plant --bench dynamics\n```\n\
                ```rust\nfn not_from_any_file() {}\n```\n\
                ```rust\n// flight/src/laws/tanh_smc.rs\npub struct TanhSmc {\n    pub epsilon: Vec<f32>,\n}\n```\n";
    let mut f = Found::default();
    check_page(&Page { name: "synthetic.md", dir: root().join("docs"), text }, &mut f);
    let said = f.problems.join("\n");
    for expected in [
        "link (nowhere.md)",
        "`flight/src/target_fit.rs` is no file",
        "`control.rate_hz` is no key",
        "`mission.nope` is no key",
        "sffr has no subcommand simulate",
        "`sffr sim` has no flag --no-such-flag",
        "ground has no subcommand nonesuch",
        "package plant has no bench target dynamics",
        "Rust block 1 names no file",
        "Rust block 2 is not an excerpt of flight/src/laws/tanh_smc.rs",
    ] {
        assert!(said.contains(expected), "missed {expected:?} in:\n{said}");
    }
    assert!(!said.contains("flight.rate_hz"), "a real key was flagged:\n{said}");
    assert_eq!(f.problems.len(), 10, "{said}");
}

/// `major.minor[.patch]` as a comparable triple.
fn version(v: &str) -> (u64, u64, u64) {
    let mut n = v.split('.').map(|x| x.parse::<u64>().unwrap_or(0));
    (n.next().unwrap_or(0), n.next().unwrap_or(0), n.next().unwrap_or(0))
}

#[test]
fn the_workspaces_rust_version_is_what_its_locked_dependencies_need() {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = std::process::Command::new(cargo)
        .args(["metadata", "--format-version", "1", "--locked", "--filter-platform", "x86_64-unknown-linux-gnu"])
        .current_dir(root())
        .output()
        .unwrap();
    assert!(out.status.success(), "cargo metadata: {}", String::from_utf8_lossy(&out.stderr));
    let meta: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let ours: String = std::fs::read_to_string(root().join("Cargo.toml"))
        .unwrap()
        .lines()
        .find_map(|l| l.strip_prefix("rust-version = ").map(|v| v.trim_matches('"').to_string()))
        .expect("the workspace states a rust-version");
    let needs: Vec<(String, String)> = meta["packages"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|p| Some((p["name"].as_str()?.to_string(), p["rust_version"].as_str()?.to_string())))
        .filter(|(_, v)| version(v) > version(&ours))
        .collect();
    assert!(needs.is_empty(), "rust-version = {ours}, but these locked packages need more: {needs:?}");
}
