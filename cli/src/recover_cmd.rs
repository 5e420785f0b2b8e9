//! `lightseek recover FILE|DIR...`: repairs recordings whose recorder died (SIGKILL, power
//! cut) so that every MCAP reader's default calls open them; `lightseek record` does the same
//! to its directory when it starts (crates/record/src/recover.rs).

use std::path::PathBuf;

use anyhow::{Result, bail};
use lightseek_record::recover::{self, Outcome, RecoverError};

#[derive(clap::Args)]
pub(crate) struct Args {
    /// Recordings (.mcap), or directories of them; complete files are left as they are.
    #[arg(required = true)]
    paths: Vec<PathBuf>,
}

pub(crate) fn run(args: &Args) -> Result<()> {
    let mut failed = 0;
    for path in &args.paths {
        let results = if path.is_dir() {
            let r = recover::recover_dir(path, None);
            if r.is_empty() {
                println!("{}: no torn recordings", path.display());
            }
            r
        } else {
            vec![(path.clone(), recover::recover(path))]
        };
        for (file, r) in results {
            match r {
                Ok(Outcome::Repaired(f)) => println!(
                    "repaired {}: {} messages kept, {} -> {} bytes; {}",
                    f.path.display(),
                    f.messages,
                    f.original_bytes,
                    f.repaired_bytes,
                    f.cut
                ),
                Ok(Outcome::Complete) => println!("{}: complete (summary and footer), left as it is", file.display()),
                Ok(Outcome::RemovedEmpty) => println!("{}: empty (no header written), deleted", file.display()),
                Err(e @ RecoverError::InUse { .. }) => println!("{e}: left as it is"),
                Err(e) => {
                    eprintln!("error: {e}");
                    failed += 1;
                }
            }
        }
    }
    if failed > 0 {
        bail!("{failed} file(s) could not be repaired");
    }
    Ok(())
}
