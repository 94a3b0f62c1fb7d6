//! The `--out` folder of a command: refused when it holds another run's
//! files (unless `--force`, which removes those files and nothing else),
//! created only when there is something to write, every file written
//! whole (a temporary name in the folder, then renamed), and removed again
//! when the command fails before it wrote a result.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Context;

use super::CliError;

/// Everything a firewatch command writes into an output folder: what makes
/// a folder another run's, and all that `--force` removes.
pub(super) const WRITTEN: &[&str] = &[
    "report.json",
    "mission.png",
    "mission.svg",
    "mission.geojson",
    "coverage.png",
    "coverage.svg",
    "tlog",
    "fleet.key",
    "swarm.endpoint",
    "campaign.json",
    "plan.json",
    "plan.geojson",
    "plan.png",
    "plan.svg",
    "montecarlo.json",
    "fig4.png",
    "fig4.svg",
];

/// The suffix of a file being written (renamed to its name once whole).
const PARTIAL: &str = ".partial";

/// Whether `name` is one firewatch writes (or was writing).
fn ours(name: &str) -> bool {
    let name = name
        .strip_prefix('.')
        .map(|n| n.strip_suffix(PARTIAL).unwrap_or(n))
        .unwrap_or(name);
    WRITTEN.contains(&name)
}

/// An output folder claimed by a command.
#[derive(Debug)]
pub(super) struct OutDir {
    path: PathBuf,
    force: bool,
    /// The folder did not exist and this command made it.
    created: bool,
    /// The folder exists (made or found).
    ready: bool,
}

/// What firewatch wrote before in `dir`, sorted (empty when `dir` does not
/// exist).
fn previous(dir: &Path) -> std::io::Result<Vec<String>> {
    let mut found = Vec::new();
    match std::fs::read_dir(dir) {
        Ok(entries) => {
            for e in entries {
                let name = e?.file_name().to_string_lossy().into_owned();
                if ours(&name) {
                    found.push(name);
                }
            }
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => return Err(e),
    }
    found.sort();
    Ok(found)
}

impl OutDir {
    /// Claim `path` for `--out`, touching nothing: refused (exit 2) when
    /// it holds another run's files and `force` is not set, or is not a
    /// folder.
    pub(super) fn claim(path: &Path, force: bool) -> Result<OutDir, CliError> {
        if path.exists() && !path.is_dir() {
            return Err(CliError::Usage(format!(
                "--out {}: not a folder",
                path.display()
            )));
        }
        let found = previous(path).with_context(|| format!("cannot read {}", path.display()))?;
        if !found.is_empty() && !force {
            return Err(CliError::Usage(format!(
                "--out {} holds another run's files ({}): choose another folder, or pass --force to remove them first",
                path.display(),
                found.join(", ")
            )));
        }
        Ok(OutDir {
            path: path.to_owned(),
            force,
            created: false,
            ready: false,
        })
    }

    /// Make the folder (with `--force`, first remove the files firewatch
    /// wrote there before); its path.
    pub(super) fn create(&mut self) -> Result<&Path, CliError> {
        if !self.ready {
            if self.force {
                for name in previous(&self.path)
                    .with_context(|| format!("cannot read {}", self.path.display()))?
                {
                    let p = self.path.join(&name);
                    let r = if p.is_dir() {
                        std::fs::remove_dir_all(&p)
                    } else {
                        std::fs::remove_file(&p)
                    };
                    r.with_context(|| format!("cannot remove {}", p.display()))?;
                }
            }
            self.created = !self.path.exists();
            std::fs::create_dir_all(&self.path)
                .with_context(|| format!("cannot create {}", self.path.display()))?;
            self.ready = true;
        }
        Ok(&self.path)
    }

    /// Write `name` whole: under a temporary name, then renamed; its path.
    pub(super) fn write(&mut self, name: &str, bytes: &[u8]) -> Result<PathBuf, CliError> {
        let dir = self.create()?.to_owned();
        let path = dir.join(name);
        let tmp = dir.join(format!(".{name}{PARTIAL}"));
        let written = std::fs::File::create(&tmp)
            .and_then(|mut f| f.write_all(bytes).and_then(|_| f.sync_all()))
            .and_then(|_| std::fs::rename(&tmp, &path));
        if let Err(e) = written {
            let _ = std::fs::remove_file(&tmp);
            return Err(anyhow::Error::new(e)
                .context(format!("cannot write {}", path.display()))
                .into());
        }
        Ok(path)
    }

    /// Draw a picture `stem` whole: `draw` writes `BASE.EXT` for each
    /// extension of `exts` with a temporary base, each then renamed to
    /// `stem.EXT`.
    pub(super) fn draw<E: std::error::Error + Send + Sync + 'static>(
        &mut self,
        stem: &str,
        exts: &[&str],
        what: &str,
        draw: impl FnOnce(&Path) -> Result<(), E>,
    ) -> Result<(), CliError> {
        let dir = self.create()?.to_owned();
        // `.STEM` has no extension: the pictures are `.STEM.png`, ...
        let base = dir.join(format!(".{stem}"));
        let result = draw(&base).map_err(anyhow::Error::new).and_then(|_| {
            for ext in exts {
                let to = dir.join(format!("{stem}.{ext}"));
                std::fs::rename(base.with_extension(ext), &to)
                    .with_context(|| format!("cannot write {}", to.display()))?;
            }
            Ok(())
        });
        if let Err(e) = result {
            for ext in exts {
                let _ = std::fs::remove_file(base.with_extension(ext));
            }
            return Err(e.context(format!("cannot draw {what}")).into());
        }
        Ok(())
    }

    /// After a failure with no result written: remove what firewatch wrote
    /// into the folder, and the folder itself if this command made it.
    pub(super) fn abandon(self) {
        if !self.ready {
            return;
        }
        if let Ok(names) = previous(&self.path) {
            for name in names {
                let p = self.path.join(name);
                let _ = if p.is_dir() {
                    std::fs::remove_dir_all(&p)
                } else {
                    std::fs::remove_file(&p)
                };
            }
        }
        if self.created {
            // Only if empty: anything else in it is not ours.
            let _ = std::fs::remove_dir(&self.path);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("firewatch-out-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn a_folder_with_a_runs_files_is_refused_and_force_removes_only_those() {
        let d = scratch("reuse");
        std::fs::create_dir_all(d.join("tlog")).unwrap();
        std::fs::write(d.join("tlog/4.tlog"), "x").unwrap();
        std::fs::write(d.join("report.json"), "{}").unwrap();
        std::fs::write(d.join("notes.txt"), "mine").unwrap();
        let e = OutDir::claim(&d, false).unwrap_err();
        assert!(
            matches!(&e, CliError::Usage(m) if m.contains("report.json, tlog") && m.contains("--force")),
            "{e}"
        );
        let mut o = OutDir::claim(&d, true).unwrap();
        assert!(d.join("report.json").exists(), "claiming touches nothing");
        o.write("plan.json", b"{}").unwrap();
        assert!(!d.join("report.json").exists() && !d.join("tlog").exists());
        assert_eq!(
            std::fs::read_to_string(d.join("notes.txt")).unwrap(),
            "mine"
        );
        assert!(d.join("plan.json").exists());
        assert!(!d.join(".plan.json.partial").exists());
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn nothing_is_created_until_written_and_a_failure_leaves_nothing() {
        let d = scratch("lazy");
        let o = OutDir::claim(&d, false).unwrap();
        assert!(!d.exists());
        o.abandon();
        assert!(!d.exists());
        let mut o = OutDir::claim(&d, false).unwrap();
        o.create().unwrap();
        std::fs::write(d.join("fleet.key"), "k").unwrap();
        o.abandon();
        assert!(!d.exists(), "made by the command, removed with its files");
        // A folder that was there stays, with what is not firewatch's.
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join("notes.txt"), "mine").unwrap();
        let mut o = OutDir::claim(&d, false).unwrap();
        o.write("campaign.json", b"{}").unwrap();
        o.abandon();
        assert!(d.join("notes.txt").exists() && !d.join("campaign.json").exists());
        let _ = std::fs::remove_dir_all(&d);
    }
}
