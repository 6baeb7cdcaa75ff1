//! A minimal Foxglove WebSocket client (protocol `foxglove.sdk.v1`): connect, wait for
//! a channel's advertisement, subscribe, count the messages. `pursuit bench` uses it
//! to load `pursuit view` as the Foxglove app would while it measures the daemon.
//! (The system test speaks the protocol from Python instead, with a client we did not
//! write: `tests/py/foxglove_client.py`.)

use std::io::ErrorKind;
use std::net::{TcpStream, ToSocketAddrs};
use std::time::{Duration, Instant};

use serde_json::{Value, json};
use tungstenite::client::IntoClientRequest;
use tungstenite::{Message, WebSocket};

/// The subprotocol the SDK's server speaks.
pub const SUBPROTOCOL: &str = "foxglove.sdk.v1";
/// Opcode of a binary message-data frame.
const MESSAGE_DATA: u8 = 0x01;
/// The subscription id the probe uses.
const SUBSCRIPTION_ID: u32 = 1;

/// A failure of the probe, naming the server.
#[derive(Debug, thiserror::Error)]
pub enum ProbeError {
    /// No connection.
    #[error("cannot connect to {addr}: {reason}")]
    Connect {
        /// host:port.
        addr: String,
        /// Why.
        reason: String,
    },
    /// The topic was not advertised in time.
    #[error("{addr} did not advertise {topic} within {seconds} s")]
    NotAdvertised {
        /// host:port.
        addr: String,
        /// The topic.
        topic: String,
        /// The wait.
        seconds: f64,
    },
    /// The connection failed after it was made.
    #[error("{addr}: {reason}")]
    Protocol {
        /// host:port.
        addr: String,
        /// Why.
        reason: String,
    },
}

/// What the probe saw.
#[derive(Debug, Clone, PartialEq)]
pub struct Probed {
    /// The channel's schema name.
    pub schema_name: String,
    /// Its advertised `rate_hz` metadata, if any.
    pub advertised_rate_hz: Option<f64>,
    /// Messages received after subscribing.
    pub messages: u64,
    /// From the first message to the last, s.
    pub span_s: f64,
}

impl Probed {
    /// Messages per second between the first and the last.
    pub fn rate_hz(&self) -> f64 {
        if self.messages < 2 || self.span_s <= 0.0 {
            0.0
        } else {
            (self.messages - 1) as f64 / self.span_s
        }
    }
}

/// Connects to `host:port`, subscribes to `topic` and counts its messages for
/// `listen` after the subscription; gives up after `advertise_timeout` without the
/// advertisement.
pub fn probe(
    host: &str,
    port: u16,
    topic: &str,
    advertise_timeout: Duration,
    listen: Duration,
) -> Result<Probed, ProbeError> {
    let addr = format!("{host}:{port}");
    let connect = |reason: String| ProbeError::Connect {
        addr: addr.clone(),
        reason,
    };
    let protocol = |reason: String| ProbeError::Protocol {
        addr: addr.clone(),
        reason,
    };
    let sock = addr
        .to_socket_addrs()
        .map_err(|e| connect(e.to_string()))?
        .next()
        .ok_or_else(|| connect("no address".into()))?;
    let stream = TcpStream::connect_timeout(&sock, Duration::from_secs(5))
        .map_err(|e| connect(e.to_string()))?;
    let mut request = format!("ws://{addr}/")
        .into_client_request()
        .map_err(|e| connect(e.to_string()))?;
    request.headers_mut().insert(
        "Sec-WebSocket-Protocol",
        SUBPROTOCOL
            .parse()
            .map_err(|e: tungstenite::http::header::InvalidHeaderValue| connect(e.to_string()))?,
    );
    stream
        .set_read_timeout(Some(Duration::from_secs(5)))
        .map_err(|e| connect(e.to_string()))?;
    let (mut ws, _) = tungstenite::client(request, stream).map_err(|e| connect(e.to_string()))?;
    ws.get_ref()
        .set_read_timeout(Some(Duration::from_millis(100)))
        .map_err(|e| connect(e.to_string()))?;
    let started = Instant::now();
    let mut subscribed: Option<(String, Option<f64>)> = None;
    let mut first: Option<Instant> = None;
    let mut last = Instant::now();
    let mut messages = 0u64;
    let listen_end = |first: Option<Instant>| first.is_some_and(|f| f.elapsed() >= listen);
    loop {
        if subscribed.is_none() && started.elapsed() >= advertise_timeout {
            return Err(ProbeError::NotAdvertised {
                addr,
                topic: topic.to_owned(),
                seconds: advertise_timeout.as_secs_f64(),
            });
        }
        if subscribed.is_some()
            && (listen_end(first) || started.elapsed() > advertise_timeout + listen)
        {
            break;
        }
        match ws.read() {
            Ok(Message::Text(t)) => {
                if subscribed.is_none() {
                    subscribed =
                        subscribe_if_advertised(&mut ws, t.as_str(), topic).map_err(protocol)?;
                }
            }
            Ok(Message::Binary(b)) => {
                if b.first() == Some(&MESSAGE_DATA)
                    && b.get(1..5) == Some(&SUBSCRIPTION_ID.to_le_bytes()[..])
                {
                    messages += 1;
                    last = Instant::now();
                    first.get_or_insert(last);
                }
            }
            Ok(_) => {}
            Err(tungstenite::Error::Io(e))
                if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {}
            Err(e) => return Err(protocol(e.to_string())),
        }
    }
    let _ = ws.close(None);
    let (schema_name, advertised_rate_hz) = subscribed.unwrap_or_default();
    Ok(Probed {
        schema_name,
        advertised_rate_hz,
        messages,
        span_s: first.map_or(0.0, |f| last.duration_since(f).as_secs_f64()),
    })
}

/// On an `advertise` naming `topic`: sends the subscription and returns the channel's
/// schema name and advertised rate.
fn subscribe_if_advertised(
    ws: &mut WebSocket<TcpStream>,
    text: &str,
    topic: &str,
) -> Result<Option<(String, Option<f64>)>, String> {
    let v: Value =
        serde_json::from_str(text).map_err(|e| format!("bad JSON from the server: {e}"))?;
    if v["op"] != "advertise" {
        return Ok(None);
    }
    let Some(ch) = v["channels"]
        .as_array()
        .and_then(|cs| cs.iter().find(|c| c["topic"] == topic))
    else {
        return Ok(None);
    };
    let id = ch["id"]
        .as_u64()
        .ok_or("an advertised channel without an id")?;
    let sub =
        json!({"op": "subscribe", "subscriptions": [{"id": SUBSCRIPTION_ID, "channelId": id}]});
    ws.send(Message::Text(sub.to_string().into()))
        .map_err(|e| e.to_string())?;
    let rate = ch["metadata"]["rate_hz"]
        .as_str()
        .and_then(|s| s.parse().ok());
    Ok(Some((
        ch["schemaName"].as_str().unwrap_or_default().to_owned(),
        rate,
    )))
}
