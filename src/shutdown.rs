//! What stops a long-running command: Ctrl-C, or SIGTERM where there are
//! signals (systemd, `kill`, `firewatch run --processes` stopping its
//! companions).

/// Resolves when the process is asked to stop.
pub async fn requested() -> std::io::Result<()> {
    #[cfg(unix)]
    {
        use tokio::signal::unix::{signal, SignalKind};
        let mut term = signal(SignalKind::terminate())?;
        tokio::select! {
            r = tokio::signal::ctrl_c() => r,
            _ = term.recv() => Ok(()),
        }
    }
    #[cfg(not(unix))]
    {
        tokio::signal::ctrl_c().await
    }
}
