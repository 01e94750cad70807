//! `sffr results run | render`.

use crate::common::Error;
use crate::flags::ResultsCmd;

/// `sffr results run | render`.
pub(crate) fn results(cmd: ResultsCmd) -> Result<(), Error> {
    use sffr::results;
    match cmd {
        ResultsCmd::Run { names, root } => {
            let chosen = if names.is_empty() {
                results::EXPERIMENTS.iter().collect::<Vec<_>>()
            } else {
                names.iter().map(|n| results::find(n)).collect::<Result<Vec<_>, _>>().map_err(Error::BadInput)?
            };
            let mut progress = ground::progress::Progress::new(chosen.len() as u64, "sffr results run");
            for e in chosen {
                let p = results::run(&root, e).map_err(Error::Failed)?;
                progress.inc(1);
                println!("{}: {} in {:.0} s", e.name, p.command, p.wall_s);
            }
            progress.finish();
            println!("now `sffr results render` and commit docs/results and README.md");
            Ok(())
        }
        ResultsCmd::Render { check, root } => {
            let stale = results::render(&root, check).map_err(Error::Failed)?;
            for p in &stale {
                println!("{} {}", if check { "differs from its data:" } else { "wrote" }, p.display());
            }
            if check && !stale.is_empty() {
                return Err(Error::Failed(format!(
                    "{} generated files differ from the committed data (sffr results render writes them)",
                    stale.len()
                )));
            }
            if stale.is_empty() {
                println!("every results page is current");
            }
            Ok(())
        }
    }
}
