//! The live page: one HTML page with its script and style embedded in the
//! binary (no Node build, no tile server, nothing from the internet),
//! served by axum, that draws the [`Picture`] as vectors and follows it
//! by server-sent events. Routes:
//!
//! - `/`: the page (`src/serve/page.html`);
//! - `/page.js`: its script (`src/serve/page.js`);
//! - `/picture.json`: the picture now, as JSON;
//! - `/events`: server-sent events, one `picture` event with the JSON on
//!   every new picture (the runner publishes about twice a second).
//!
//! The picture is turned into JSON once per change, whatever the number
//! of clients (docs/benchmarks.md measures 50).

use std::convert::Infallible;
use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Duration;

use axum::extract::State;
use axum::http::header;
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{Html, IntoResponse};
use axum::routing::get;
use axum::Router;
use tokio::net::TcpListener;
use tokio::sync::watch;

use crate::cot::Picture;

/// The page.
pub const PAGE: &str = include_str!("page.html");
/// Its script.
pub const SCRIPT: &str = include_str!("page.js");

/// Why the page cannot be served.
#[derive(Debug, thiserror::Error)]
#[error("--serve {addr}: cannot listen: {source}")]
pub struct ServeError {
    /// The address asked for.
    pub addr: String,
    /// Cause.
    pub source: std::io::Error,
}

/// Listen on `addr` (`HOST:PORT`; port 0 picks one): the listener and the
/// address it got.
pub async fn listen(addr: &str) -> Result<(TcpListener, SocketAddr), ServeError> {
    let err = |source| ServeError {
        addr: addr.to_owned(),
        source,
    };
    let l = TcpListener::bind(addr).await.map_err(err)?;
    let a = l.local_addr().map_err(err)?;
    Ok((l, a))
}

/// Serve the page on `listener`, following `picture`, until `stop` turns
/// true (then open event streams end too).
pub async fn serve(
    listener: TcpListener,
    mut picture: watch::Receiver<Picture>,
    mut stop: watch::Receiver<bool>,
) -> std::io::Result<()> {
    let first = Arc::new(to_json(&picture.borrow_and_update()));
    let (json_tx, json_rx) = watch::channel(first);
    let mut stop_json = stop.clone();
    // One JSON per picture, for every client.
    tokio::spawn(async move {
        loop {
            tokio::select! {
                r = picture.changed() => {
                    if r.is_err() {
                        break;
                    }
                    let j = to_json(&picture.borrow_and_update());
                    json_tx.send_replace(Arc::new(j));
                }
                _ = stop_json.changed() => break,
            }
        }
    });
    let app = Router::new()
        .route("/", get(page))
        .route("/page.js", get(script))
        .route("/picture.json", get(now))
        .route("/events", get(events))
        .with_state(json_rx);
    axum::serve(listener, app)
        .with_graceful_shutdown(async move {
            let _ = stop.wait_for(|s| *s).await;
        })
        .await
}

fn to_json(p: &Picture) -> String {
    serde_json::to_string(p).unwrap_or_else(|e| format!("{{\"error\":\"{e}\"}}"))
}

type Json = watch::Receiver<Arc<String>>;

async fn page() -> Html<&'static str> {
    Html(PAGE)
}

async fn script() -> impl IntoResponse {
    (
        [(header::CONTENT_TYPE, "text/javascript; charset=utf-8")],
        SCRIPT,
    )
}

async fn now(State(json): State<Json>) -> impl IntoResponse {
    let j = json.borrow().clone();
    (
        [(header::CONTENT_TYPE, "application/json")],
        j.as_str().to_owned(),
    )
}

async fn events(
    State(mut json): State<Json>,
) -> Sse<impl futures_util::Stream<Item = Result<Event, Infallible>>> {
    // The picture now first, then every new one.
    json.mark_changed();
    let stream = futures_util::stream::unfold(json, |mut json| async move {
        json.changed().await.ok()?;
        let j = json.borrow_and_update().clone();
        Some((Ok(Event::default().event("picture").data(j.as_str())), json))
    });
    Sse::new(stream).keep_alive(KeepAlive::new().interval(Duration::from_secs(10)))
}
