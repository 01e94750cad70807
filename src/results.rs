//! `sffr results`: every figure the README and `docs/results/` quote is an
//! experiment's committed data, and every page is rendered from it — so a
//! page cannot disagree with its data, and a figure changes only when its
//! experiment is re-run and the data committed.
//!
//! An experiment ([`EXPERIMENTS`]) is one `sffr` command. [`run`] runs it
//! into `docs/results/NAME/` (its own JSON and figures) and writes
//! `provenance.json` beside them: the command, the commit, the machine and
//! the date. [`render`] reads the committed data, re-runs nothing, and
//! writes each experiment's page, the index `docs/results/README.md` and
//! the README's headline table between its markers; with `check` it
//! writes nothing and names every page that differs from what the data
//! says (a test runs it).

use crate::bench::all::Report;
use crate::compare::Comparison;
use crate::pareto::Pareto;
use crate::sweep::Sweep;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What kind of `sffr` command an experiment is, and so which data file it writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Compare,
    Sweep,
    Pareto,
    Bench,
    Restart,
    Soak,
}

impl Kind {
    /// The subcommand and the data file it writes into the experiment's folder.
    fn command(self) -> (&'static [&'static str], &'static str) {
        match self {
            Kind::Compare => (&["compare"], "compare.json"),
            Kind::Sweep => (&["sweep"], "sweep.json"),
            Kind::Pareto => (&["pareto"], "pareto.json"),
            Kind::Bench => (&["bench", "all"], "bench.json"),
            Kind::Restart => (&["bench", "restart"], "restart.json"),
            Kind::Soak => (&["bench", "soak"], "soak.json"),
        }
    }
}

/// One experiment: an `sffr` command whose output the docs quote.
#[derive(Clone, Copy, Debug)]
pub struct Experiment {
    /// Its folder under `docs/results/`.
    pub name: &'static str,
    pub title: &'static str,
    pub kind: Kind,
    /// The command's options (besides where it writes).
    pub args: &'static [&'static str],
}

/// The experiments the docs quote, in the order `run` runs them.
pub const EXPERIMENTS: [Experiment; 8] = [
    Experiment {
        name: "default-mission",
        title: "RSMC and CSMC on the default mission (flight-grade sensors)",
        kind: Kind::Compare,
        args: &["--baselines", "--no-figures"],
    },
    Experiment {
        name: "paper-tables",
        title: "The paper's Tables 1 and 2 (noise-free), and the baselines",
        kind: Kind::Compare,
        args: &["--profile", "noise-free", "--baselines"],
    },
    Experiment {
        name: "campaign",
        title: "Monte-Carlo campaign: 200 missions of model, target, sensor and actuator mismatch, five laws",
        kind: Kind::Sweep,
        args: &["--runs", "200"],
    },
    Experiment {
        name: "fronts",
        title: "Every law tuned on its own terms: Pareto fronts (flight-grade sensors)",
        kind: Kind::Pareto,
        args: &[],
    },
    Experiment {
        name: "fronts-noise-free",
        title: "Pareto fronts on the paper's noise-free cases",
        kind: Kind::Pareto,
        args: &["--profile", "noise-free"],
    },
    Experiment { name: "performance", title: "Performance (sffr bench all)", kind: Kind::Bench, args: &[] },
    Experiment {
        name: "warm-restart",
        title: "The flight process killed mid-mission and restarted warm (sffr bench restart)",
        kind: Kind::Restart,
        args: &[],
    },
    Experiment {
        name: "soak",
        title: "Soak: realtime, three processes, then through the HIL bridge to the rig emulator (sffr bench soak)",
        kind: Kind::Soak,
        args: &["--minutes", "30", "--floor-seconds", "30"],
    },
];

/// Which run made an experiment's data.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// The command, as a user would type it from the repository root.
    pub command: String,
    /// `git rev-parse HEAD`, with `+dirty` when the tree had uncommitted changes.
    pub commit: String,
    /// CPU model, core count and kernel.
    pub machine: String,
    /// UTC, ISO 8601.
    pub date: String,
    /// How long the command took (s).
    pub wall_s: f64,
}

/// The folder of `e` under `root` (the repository).
pub fn folder(root: &Path, e: &Experiment) -> PathBuf {
    root.join("docs/results").join(e.name)
}

/// The experiment named `name`.
pub fn find(name: &str) -> Result<&'static Experiment, String> {
    EXPERIMENTS.iter().find(|e| e.name == name).ok_or_else(|| {
        let known: Vec<&str> = EXPERIMENTS.iter().map(|e| e.name).collect();
        format!("no experiment '{name}' (experiments: {})", known.join(", "))
    })
}

/// The command line of `e` writing into `dir`, without the program name.
fn argv(e: &Experiment, dir: &Path) -> Vec<String> {
    let (sub, data) = e.kind.command();
    let mut v: Vec<String> = sub.iter().map(|s| s.to_string()).collect();
    v.extend(e.args.iter().map(|s| s.to_string()));
    match e.kind {
        Kind::Bench | Kind::Restart => {
            v.extend(["--out".into(), dir.join(data).display().to_string()]);
        }
        _ => v.extend(["--out".into(), dir.display().to_string()]),
    }
    v
}

fn git(root: &Path, args: &[&str]) -> Option<String> {
    let out = std::process::Command::new("git").arg("-C").arg(root).args(args).output().ok()?;
    out.status.success().then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

/// The commit of `root`, `+dirty` if anything but what `render` writes
/// (`docs/results/`, `README.md`) is changed.
pub(crate) fn commit(root: &Path) -> String {
    let head = git(root, &["rev-parse", "HEAD"]).unwrap_or_else(|| "unknown".into());
    let dirty = git(root, &["status", "--porcelain", "--", ".", ":!docs/results", ":!README.md"])
        .is_some_and(|s| !s.is_empty());
    if dirty {
        format!("{head}+dirty")
    } else {
        head
    }
}

/// Run `e` with this executable into its folder and write its provenance;
/// returns the provenance.
pub fn run(root: &Path, e: &Experiment) -> Result<Provenance, String> {
    let dir = folder(root, e);
    std::fs::create_dir_all(&dir).map_err(|err| format!("cannot create {}: {err}", dir.display()))?;
    let rel = Path::new("docs/results").join(e.name);
    let args = argv(e, &rel);
    let exe = std::env::current_exe().map_err(|err| format!("cannot find this executable: {err}"))?;
    let t0 = Instant::now();
    let status = std::process::Command::new(exe)
        .args(&args)
        .current_dir(root)
        .stdout(std::process::Stdio::null())
        .status()
        .map_err(|err| format!("cannot run sffr {}: {err}", args.join(" ")))?;
    if !status.success() {
        return Err(format!("sffr {} failed ({status})", args.join(" ")));
    }
    let m = crate::bench::all::machine();
    let p = Provenance {
        command: format!("sffr {}", args.join(" ")),
        commit: commit(root),
        machine: format!("{}, {} cores, Linux {}", m.cpu, m.cores, m.kernel),
        date: m.date_utc,
        wall_s: t0.elapsed().as_secs_f64(),
    };
    let json = serde_json::to_string_pretty(&p).map_err(|err| err.to_string())?;
    std::fs::write(dir.join("provenance.json"), json + "\n").map_err(|err| err.to_string())?;
    // The command's own markdown: the page rendered from the data replaces it.
    let _ = std::fs::remove_file(dir.join(e.kind.command().1.replace(".json", ".md")));
    Ok(p)
}

/// An experiment's committed data.
pub enum Data {
    Compare(Box<Comparison>),
    Sweep(Box<Sweep>),
    Pareto(Box<Pareto>),
    Bench(Box<Report>),
    Restart(Box<crate::bench::restart::RestartReport>),
    Soak(Box<crate::bench::soak::SoakReport>),
}

fn read<T: serde::de::DeserializeOwned>(p: &Path) -> Result<T, String> {
    let text = std::fs::read_to_string(p).map_err(|e| format!("cannot read {}: {e}", p.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", p.display()))
}

/// `e`'s provenance and data, as committed.
pub fn load(root: &Path, e: &Experiment) -> Result<(Provenance, Data), String> {
    let dir = folder(root, e);
    let p = read(&dir.join("provenance.json"))?;
    let file = dir.join(e.kind.command().1);
    let d = match e.kind {
        Kind::Compare => Data::Compare(Box::new(read(&file)?)),
        Kind::Sweep => Data::Sweep(Box::new(read(&file)?)),
        Kind::Pareto => Data::Pareto(Box::new(read(&file)?)),
        Kind::Bench => Data::Bench(Box::new(read(&file)?)),
        Kind::Restart => Data::Restart(Box::new(read(&file)?)),
        Kind::Soak => Data::Soak(Box::new(read(&file)?)),
    };
    Ok((p, d))
}

/// The provenance as the first lines of a page.
fn provenance_block(p: &Provenance) -> String {
    format!(
        "> Generated by `sffr results render` from `provenance.json` and the data beside it; do not edit.\n\
         > Made by `{}` at commit `{}` on {}, {} ({:.0} s).\n> Re-run: `cargo run --release -- results run NAME`.\n",
        p.command, p.commit, p.machine, p.date, p.wall_s
    )
}

/// `e`'s page: its title, provenance and the command's own tables.
pub fn page(e: &Experiment, p: &Provenance, d: &Data) -> String {
    let body = match d {
        Data::Compare(c) => crate::compare::markdown(c),
        Data::Sweep(s) => crate::sweep::markdown(s),
        Data::Pareto(x) => crate::pareto::markdown(x),
        Data::Bench(r) => crate::bench::all::markdown(r),
        Data::Restart(r) => crate::bench::restart::markdown(r),
        Data::Soak(r) => crate::bench::soak::markdown(r),
    };
    // The command's own title is replaced by the experiment's.
    let body = body.strip_prefix('#').map(|b| b.split_once('\n').map_or("", |(_, rest)| rest)).unwrap_or(&body);
    format!("# {}\n\n{}\n{}", e.title, provenance_block(p).replace("NAME", e.name), body.trim_start())
}

/// The rows the data gives the page's longest table at the least, and
/// what a row is: a page that renders fewer has lost data on the way.
fn entries(d: &Data) -> (usize, &'static str) {
    match d {
        Data::Compare(c) => (c.cases.len(), "cases"),
        Data::Sweep(s) => {
            let mut laws: Vec<&str> = s.outcomes.iter().map(|o| o.controller.as_str()).collect();
            laws.sort_unstable();
            laws.dedup();
            (laws.len(), "controllers in its outcomes")
        }
        Data::Pareto(x) => (x.cases.len() * x.conditions.len(), "panels (case × condition)"),
        Data::Bench(r) => (r.targets.len(), "targets"),
        Data::Restart(r) => (r.runs.len(), "runs"),
        Data::Soak(r) => {
            let phases = r.legs.first().and_then(|l| l.flight_loop).map_or(0, |l| l.phases.len());
            (3 + phases, "rows of its flight loop (three figures and the phases)")
        }
    }
}

/// The body rows (header and separator left out) of `page`'s longest
/// markdown table.
pub fn longest_table(page: &str) -> usize {
    let mut longest = 0;
    let mut run = 0usize;
    for line in page.lines().chain(std::iter::once("")) {
        if line.starts_with('|') {
            run += 1;
        } else {
            longest = longest.max(run.saturating_sub(2));
            run = 0;
        }
    }
    longest
}

/// `e`'s page, refused when its longest table holds fewer rows than its
/// data has entries.
fn checked_page(e: &Experiment, p: &Provenance, d: &Data) -> Result<String, String> {
    let text = page(e, p, d);
    let (want, what) = entries(d);
    let rows = longest_table(&text);
    if rows < want {
        return Err(format!(
            "docs/results/{}/README.md would show a table of {rows} rows, but its data has {want} {what}",
            e.name
        ));
    }
    Ok(text)
}

/// Markers around the README's headline table.
pub const HEADLINE_BEGIN: &str = "<!-- results:headline (generated by `sffr results render`) -->";
pub const HEADLINE_END: &str = "<!-- results:headline end -->";

/// The README's headline table: the default mission, and the paper's
/// noise-free Table 2 beside the paper's figures.
pub fn headline(default: &Comparison, paper: &Comparison) -> String {
    let mut m = String::new();
    let _ = writeln!(
        m,
        "| mission | law | CIF | energy (J) | end-effector error at the end (m) | success | the paper's CIF | regenerate |"
    );
    let _ = writeln!(m, "|---|---|---|---|---|---|---|---|");
    let worst = |v: &[f64]| v.iter().fold(0.0f64, |a, x| a.max(*x));
    let rows = [
        ("default: capture, servo, flight-grade sensors", default, "default-mission", None),
        ("the paper's Table 2: capture, servo, noise-free", paper, "paper-tables", Some(())),
    ];
    for (label, cmp, name, paper_cols) in rows {
        let case = "capture/servo";
        let Some(c) = cmp.cases.iter().find(|c| c.name == case) else { continue };
        for (law, s, k) in [("RSMC", &c.rsmc, 1), ("CSMC", &c.csmc, 0)] {
            let theirs = paper_cols.map_or("—".to_string(), |_| format!("{:.3}", crate::compare::PAPER_TABLE2[k].2));
            let _ = writeln!(
                m,
                "| {label} | {law} | {:.3} | {:.4} | {:.1e} | {} | {theirs} | `sffr results run {name}` |",
                s.cif,
                s.energy_j,
                worst(&s.ee_error_final_m),
                if s.success { "yes" } else { "no" },
            );
        }
    }
    m
}

/// The index of `docs/results/`: each experiment, its command and when it ran.
fn index(loaded: &[(&Experiment, Provenance)]) -> String {
    let mut m = String::from(
        "# Results\n\n> Generated by `sffr results render`; do not edit. Each folder holds an experiment's data \
         (its command's JSON and figures, and `provenance.json`) and its page.\n\n\
         | experiment | command | commit | date | machine |\n|---|---|---|---|---|\n",
    );
    for (e, p) in loaded {
        let short = p.commit.get(..12).unwrap_or(&p.commit);
        let _ = writeln!(
            m,
            "| [{}]({}/README.md) | `{}` | `{short}` | {} | {} |",
            e.title, e.name, p.command, p.date, p.machine
        );
    }
    m
}

/// `text` between the markers of `readme` replaced by `table`.
fn with_headline(readme: &str, table: &str) -> Result<String, String> {
    let (Some(b), Some(e)) = (readme.find(HEADLINE_BEGIN), readme.find(HEADLINE_END)) else {
        return Err(format!("README.md has no headline markers ({HEADLINE_BEGIN} … {HEADLINE_END})"));
    };
    let start = b + HEADLINE_BEGIN.len();
    Ok(format!("{}\n{}{}", &readme[..start], table, &readme[e..]))
}

/// Every generated file and its text, from the committed data under `root`.
pub fn rendered(root: &Path) -> Result<Vec<(PathBuf, String)>, String> {
    let mut out = Vec::new();
    let mut loaded = Vec::new();
    let mut compares = std::collections::HashMap::new();
    for e in &EXPERIMENTS {
        let (p, d) = load(root, e)?;
        out.push((folder(root, e).join("README.md"), checked_page(e, &p, &d)?));
        if let Data::Compare(c) = d {
            compares.insert(e.name, c);
        }
        loaded.push((e, p));
    }
    out.push((root.join("docs/results/README.md"), index(&loaded)));
    let (Some(default), Some(paper)) = (compares.get("default-mission"), compares.get("paper-tables")) else {
        return Err("the headline needs the default-mission and paper-tables experiments".into());
    };
    let readme = std::fs::read_to_string(root.join("README.md")).map_err(|e| format!("cannot read README.md: {e}"))?;
    out.push((root.join("README.md"), with_headline(&readme, &headline(default, paper))?));
    Ok(out)
}

/// Write every generated file, or with `check` only compare: the files
/// that differ from what the data says (empty: all current).
pub fn render(root: &Path, check: bool) -> Result<Vec<PathBuf>, String> {
    let mut stale = Vec::new();
    for (path, text) in rendered(root)? {
        if std::fs::read_to_string(&path).ok().as_deref() == Some(text.as_str()) {
            continue;
        }
        if !check {
            std::fs::write(&path, &text).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        }
        stale.push(path);
    }
    Ok(stale)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn experiments_are_found_by_name_and_write_into_their_folder() {
        let e = find("paper-tables").unwrap();
        let a = argv(e, Path::new("docs/results/paper-tables"));
        assert_eq!(a, ["compare", "--profile", "noise-free", "--baselines", "--out", "docs/results/paper-tables"]);
        let b = argv(find("performance").unwrap(), Path::new("d"));
        assert_eq!(b, ["bench", "all", "--out", "d/bench.json"]);
        assert!(find("nope").unwrap_err().contains("default-mission"));
    }

    #[test]
    fn the_headline_goes_between_the_markers_and_nowhere_else() {
        let readme = format!("a\n{HEADLINE_BEGIN}\nold\n{HEADLINE_END}\nb\n");
        let got = with_headline(&readme, "new\n").unwrap();
        assert_eq!(got, format!("a\n{HEADLINE_BEGIN}\nnew\n{HEADLINE_END}\nb\n"));
        assert!(with_headline("no markers", "x").is_err());
    }

    #[test]
    fn the_longest_table_counts_body_rows_only() {
        assert_eq!(longest_table("a\n| h |\n|---|\n| 1 |\n| 2 |\n\n| h |\n|---|\n| 3 |\n"), 2);
        assert_eq!(longest_table("| h |\n|---|\n"), 0);
        assert_eq!(longest_table("no table"), 0);
    }

    #[test]
    fn a_page_that_drops_its_datas_rows_is_refused() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let e = find("campaign").unwrap();
        let (p, d) = load(root, e).unwrap();
        let page = checked_page(e, &p, &d).unwrap();
        assert!(page.contains("| RSMC |"), "{page}");
        // The data as it was read when `aggregates` was skipped on read.
        let Data::Sweep(mut s) = d else { panic!("the campaign is a sweep") };
        s.aggregates.clear();
        let err = checked_page(e, &p, &Data::Sweep(s)).unwrap_err();
        assert!(err.contains("campaign") && err.contains("0 rows") && err.contains("5 controllers"), "{err}");
    }
}
