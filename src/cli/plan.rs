//! `firewatch plan`: one scenario.

pub(super) fn run(_a: PlanArgs) -> Result<(), super::CliError> {
    Ok(())
}

/// Arguments of `firewatch plan`.
#[derive(Debug, clap::Args)]
pub struct PlanArgs {
    #[command(flatten)]
    common: super::Common,
}
