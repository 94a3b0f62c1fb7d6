//! What stops a long-running command: Ctrl-C (SIGINT), or SIGTERM where
//! there are signals (systemd, `kill`, `firewatch run --processes`
//! stopping its companions).

/// The stop signals, listened for from the moment [`listen`] returns: a
/// signal that arrives before [`Stop::recv`] is first awaited is not lost
/// (nor does it kill the process).
pub struct Stop {
    #[cfg(unix)]
    int: tokio::signal::unix::Signal,
    #[cfg(unix)]
    term: tokio::signal::unix::Signal,
}

/// Listen for SIGINT and SIGTERM from now on (inside a tokio runtime).
pub fn listen() -> std::io::Result<Stop> {
    #[cfg(unix)]
    {
        use tokio::signal::unix::{signal, SignalKind};
        Ok(Stop {
            int: signal(SignalKind::interrupt())?,
            term: signal(SignalKind::terminate())?,
        })
    }
    #[cfg(not(unix))]
    {
        Ok(Stop {})
    }
}

impl Stop {
    /// Resolves when the process is asked to stop.
    pub async fn recv(&mut self) -> std::io::Result<()> {
        #[cfg(unix)]
        {
            tokio::select! {
                _ = self.int.recv() => Ok(()),
                _ = self.term.recv() => Ok(()),
            }
        }
        #[cfg(not(unix))]
        {
            tokio::signal::ctrl_c().await
        }
    }
}

/// Resolves when the process is asked to stop (listening from the first
/// poll on).
pub async fn requested() -> std::io::Result<()> {
    listen()?.recv().await
}
