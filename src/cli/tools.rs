//! `firewatch completions SHELL` and `firewatch manpage`: the command line
//! described for a shell (clap_complete) and for man(1) (clap_mangen).

use std::io::Write;
use std::path::PathBuf;

use anyhow::Context;

use super::CliError;

/// Arguments of `firewatch completions`.
#[derive(Debug, clap::Args)]
pub struct CompletionsArgs {
    /// The shell, e.g. `firewatch completions bash > /etc/bash_completion.d/firewatch`.
    #[arg(value_enum)]
    shell: clap_complete::Shell,
}

/// Arguments of `firewatch manpage`.
#[derive(Debug, clap::Args)]
pub struct ManpageArgs {
    /// Write the page to this file (e.g. firewatch.1) instead of standard
    /// output; `man ./firewatch.1` shows it.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
}

pub(super) fn completions(a: CompletionsArgs) -> Result<(), CliError> {
    let mut cmd = super::command();
    let mut text = Vec::new();
    clap_complete::generate(a.shell, &mut cmd, "firewatch", &mut text);
    std::io::stdout()
        .write_all(&text)
        .context("cannot write to standard output")?;
    Ok(())
}

pub(super) fn manpage(a: ManpageArgs) -> Result<(), CliError> {
    let mut page = Vec::new();
    clap_mangen::Man::new(super::command())
        .render(&mut page)
        .context("cannot render the man page")?;
    match a.out {
        Some(path) => {
            // Whole or not at all: a temporary name, then renamed.
            let tmp = path.with_extension("partial");
            std::fs::write(&tmp, &page)
                .and_then(|_| std::fs::rename(&tmp, &path))
                .inspect_err(|_| {
                    let _ = std::fs::remove_file(&tmp);
                })
                .with_context(|| format!("cannot write {}", path.display()))?;
            println!("wrote {}", path.display());
        }
        None => std::io::stdout()
            .write_all(&page)
            .context("cannot write to standard output")?,
    }
    Ok(())
}
