//! The figures the docs quote cannot go stale: every results page and the
//! README's headline table are what `sffr results render` makes of the
//! committed data, and a page edited by hand is caught.

use crate::common::*;
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn render_check(root: &Path) -> std::process::Output {
    sffr().args(["results", "render", "--check", "--root"]).arg(root).output().unwrap()
}

fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let dst = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_tree(&e.path(), &dst);
        } else {
            std::fs::copy(e.path(), dst).unwrap();
        }
    }
}

#[test]
fn every_results_page_and_the_readme_are_what_the_committed_data_says() {
    let out = render_check(&repo());
    assert!(
        out.status.success(),
        "run `cargo run --release -- results render` and commit:\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn a_figure_typed_by_hand_is_caught_and_render_puts_the_datas_back() {
    let root = out_dir("results-copy");
    copy_tree(&repo().join("docs/results"), &root.join("docs/results"));
    std::fs::copy(repo().join("README.md"), root.join("README.md")).unwrap();
    assert!(render_check(&root).status.success(), "the copy starts current");
    // Change one figure of the headline table, as a hand edit would.
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let begin = readme.find("<!-- results:headline").unwrap();
    let row = begin + readme[begin..].find("| default").unwrap();
    let edited = format!("{}| edited {}", &readme[..row], &readme[row + 1..]);
    std::fs::write(root.join("README.md"), edited).unwrap();
    let page = root.join("docs/results/paper-tables/README.md");
    let text = std::fs::read_to_string(&page).unwrap();
    std::fs::write(&page, text.replacen('1', "7", 1)).unwrap();
    let out = render_check(&root);
    assert!(!out.status.success());
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(said.contains("README.md") && said.contains("paper-tables"), "{said}");
    // Rendering writes the data's figures back; then the check passes.
    let w = sffr().args(["results", "render", "--root"]).arg(&root).output().unwrap();
    assert!(w.status.success(), "{}", String::from_utf8_lossy(&w.stderr));
    assert!(render_check(&root).status.success());
    assert_eq!(std::fs::read_to_string(root.join("README.md")).unwrap(), readme);
    let _ = std::fs::remove_dir_all(&root);
}
