//! Streaming a session live to Foxglove over its WebSocket protocol: every message the
//! recorder writes also goes out on a channel of the same topic, schema and encoding, so the
//! live view and the recording show the same thing.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use foxglove::{ChannelBuilder, Context, PartialMetadata, RawChannel, Schema, WebSocketServer};

use super::RecordError;

/// A Foxglove WebSocket server with one channel per topic.
pub struct LiveServer {
    ctx: Arc<Context>,
    handle: Mutex<Option<foxglove::WebSocketServerHandle>>,
    port: u16,
    host: String,
    channels: Mutex<HashMap<String, Arc<RawChannel>>>,
    /// The last message of topics sent once (the scene), for clients that join later.
    latched: Mutex<HashMap<String, Vec<u8>>>,
}

/// Topics whose last message is sent again to clients that connect late.
const LATCHED: [&str; 1] = [super::topics::SCENE];

impl std::fmt::Debug for LiveServer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "LiveServer(ws://{}:{})", self.host, self.port)
    }
}

impl LiveServer {
    /// Serves on `host:port` (port 0: any free one). Bind to 127.0.0.1 unless the session
    /// should be visible to other machines.
    pub fn start(host: &str, port: u16) -> Result<Self, RecordError> {
        let ctx = Context::new();
        let handle = WebSocketServer::new()
            .name("glovetwin")
            .bind(host, port)
            .context(&ctx)
            .start_blocking()
            .map_err(|e| RecordError::Encode {
                what: "foxglove server",
                message: format!("cannot serve on {host}:{port}: {e}"),
            })?;
        let port = handle.port();
        Ok(Self {
            ctx,
            handle: Mutex::new(Some(handle)),
            port,
            host: host.to_string(),
            channels: Mutex::new(HashMap::new()),
            latched: Mutex::new(HashMap::new()),
        })
    }

    /// The port served on (the one picked when started with port 0).
    pub fn port(&self) -> u16 {
        self.port
    }

    /// `ws://host:port`, what to give Foxglove's "Open connection".
    pub fn url(&self) -> String {
        format!("ws://{}:{}", self.host, self.port)
    }

    /// Sends one message on `topic` (its channel is made on first use).
    pub fn publish(
        &self,
        topic: &str,
        message_encoding: &str,
        schema: Option<(&str, &str, &[u8])>,
        log_time: u64,
        data: &[u8],
    ) {
        let Ok(mut channels) = self.channels.lock() else {
            return;
        };
        let channel = match channels.get(topic) {
            Some(c) => c.clone(),
            None => {
                let mut builder = ChannelBuilder::new(topic)
                    .message_encoding(message_encoding)
                    .context(&self.ctx);
                if let Some((name, encoding, bytes)) = schema {
                    builder = builder.schema(Schema::new(name, encoding, bytes.to_vec()));
                }
                match builder.build_raw() {
                    Ok(c) => {
                        channels.insert(topic.to_string(), c.clone());
                        c
                    }
                    Err(e) => {
                        tracing::warn!("foxglove channel {topic}: {e}");
                        return;
                    }
                }
            }
        };
        drop(channels);
        if LATCHED.contains(&topic)
            && let Ok(mut latched) = self.latched.lock()
        {
            latched.insert(topic.to_string(), data.to_vec());
        }
        channel.log_with_meta(
            data,
            PartialMetadata {
                log_time: Some(log_time),
            },
        );
    }
}

impl LiveServer {
    /// Sends the latched messages again (call about once a second), stamped `log_time`.
    pub fn republish_latched(&self, log_time: u64) {
        let latched: Vec<(String, Vec<u8>)> = match self.latched.lock() {
            Ok(l) => l.iter().map(|(k, v)| (k.clone(), v.clone())).collect(),
            Err(_) => return,
        };
        let channels = match self.channels.lock() {
            Ok(c) => c.clone(),
            Err(_) => return,
        };
        for (topic, data) in latched {
            if let Some(c) = channels.get(&topic) {
                c.log_with_meta(
                    &data,
                    PartialMetadata {
                        log_time: Some(log_time),
                    },
                );
            }
        }
    }

    /// Clients connected now.
    pub fn has_sinks(&self) -> bool {
        self.channels
            .lock()
            .map(|c| c.values().any(|ch| ch.has_sinks()))
            .unwrap_or(false)
    }
}

impl Drop for LiveServer {
    fn drop(&mut self) {
        if let Ok(mut h) = self.handle.lock()
            && let Some(h) = h.take()
        {
            let _ = h.stop();
        }
    }
}
