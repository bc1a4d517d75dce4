//! Authoritative worlds: each [`HostedWorld`] is a `footfall::world::World`
//! owned by its own tick thread ([`tick_loop`]), stepped at a fixed rate,
//! its characters solved in parallel on rayon's pool. Everything else
//! talks to a world through messages ([`Command`]) and reads what it
//! publishes ([`Snapshot`]s): state lives in one place and no lock is
//! held across a tick.

pub mod metrics;
mod snapshot;
mod tick_loop;

pub use metrics::Metrics;
pub use snapshot::Snapshot;

use footfall::{
    solver::Locomotion,
    wire::Layout,
    world::{Controller, PlayerInput, TerrainSpec},
};
use glam::{Quat, Vec3};
use std::collections::{HashMap, VecDeque};
use std::sync::{
    atomic::{AtomicBool, Ordering},
    mpsc, Arc, Mutex, RwLock,
};
use tokio::sync::{broadcast, oneshot};

/// Snapshots kept for delta baselines: one second at 60 Hz. A client whose
/// last acknowledgement is older gets keyframes.
pub const HISTORY: usize = 64;
/// Frames queued per client before the oldest are dropped (and counted).
pub const CLIENT_QUEUE: usize = 8;

/// A model as a world's clients see it: its slot, the catalogue id it
/// was spawned from, and its wire layout.
#[derive(Clone)]
pub struct ModelSlot {
    pub id: String,
    pub layout: Arc<Layout>,
}

/// Asks the tick thread to change the world; applied at the start of the
/// next tick, in the order sent.
pub enum Command {
    Spawn {
        model_id: String,
        loco: Arc<Locomotion>,
        position: Vec3,
        heading: Quat,
        controller: Controller,
        reply: oneshot::Sender<Result<u32, String>>,
    },
    Remove {
        id: u32,
        reply: oneshot::Sender<bool>,
    },
    Input {
        id: u32,
        input: PlayerInput,
    },
    /// Numbered moves from a predicting client; a refusal (a gap, a full
    /// queue) is sent back on `refused` for the client's socket.
    Moves {
        id: u32,
        first: u64,
        moves: Vec<PlayerInput>,
        refused: tokio::sync::mpsc::Sender<String>,
    },
}

/// Who may drive or delete a character.
#[derive(Clone)]
pub struct Owner {
    pub token: String,
    pub controller: &'static str,
}

/// One running world, shared by the HTTP handlers and the stream tasks.
pub struct HostedWorld {
    pub id: u32,
    pub tick_hz: f32,
    pub terrain: TerrainSpec,
    commands: Mutex<mpsc::Sender<Command>>,
    /// Every new snapshot, to the stream tasks (bounded: a lagging
    /// receiver loses the oldest and is told how many).
    pub frames: broadcast::Sender<Arc<Snapshot>>,
    history: Mutex<VecDeque<Arc<Snapshot>>>,
    pub models: RwLock<Vec<ModelSlot>>,
    pub owners: Mutex<HashMap<u32, Owner>>,
    stop: AtomicBool,
    pub metrics: Metrics,
}

impl HostedWorld {
    /// Starts world `id` on its own tick thread.
    pub fn start(
        id: u32,
        world: footfall::world::World,
        model_ids: Vec<String>,
        tick_hz: f32,
        metrics: Metrics,
    ) -> anyhow::Result<Arc<Self>> {
        let (tx, rx) = mpsc::channel();
        let (frames, _) = broadcast::channel(CLIENT_QUEUE);
        let models = world
            .models()
            .iter()
            .zip(model_ids)
            .map(|(loco, id)| {
                Ok(ModelSlot {
                    id,
                    layout: Arc::new(Layout::new(loco)?),
                })
            })
            .collect::<Result<Vec<_>, footfall::Error>>()?;
        let hosted = Arc::new(Self {
            id,
            tick_hz,
            terrain: world.terrain().clone(),
            commands: Mutex::new(tx),
            frames,
            history: Mutex::new(VecDeque::with_capacity(HISTORY)),
            models: RwLock::new(models),
            owners: Mutex::new(HashMap::new()),
            stop: AtomicBool::new(false),
            metrics,
        });
        hosted.metrics.worlds.inc();
        let h = hosted.clone();
        std::thread::Builder::new()
            .name(format!("world-{id}"))
            .spawn(move || tick_loop::run(h, world, rx))?;
        Ok(hosted)
    }

    /// Sends a command to the tick thread; false when it has stopped.
    pub fn send(&self, c: Command) -> bool {
        self.commands
            .lock()
            .map(|tx| tx.send(c).is_ok())
            .unwrap_or(false)
    }

    /// The newest snapshot, if a tick has run.
    pub fn latest(&self) -> Option<Arc<Snapshot>> {
        self.history.lock().ok()?.back().cloned()
    }

    /// The snapshot of `tick`, while it is in the history.
    pub fn snapshot_at(&self, tick: u64) -> Option<Arc<Snapshot>> {
        let h = self.history.lock().ok()?;
        let first = h.front()?.tick;
        let i = usize::try_from(tick.checked_sub(first)?).ok()?;
        h.get(i).filter(|s| s.tick == tick).cloned()
    }

    pub fn layouts(&self) -> Vec<ModelSlot> {
        self.models.read().map(|m| m.clone()).unwrap_or_default()
    }

    /// Stops the tick thread (at its next tick).
    pub fn stop(&self) {
        self.stop.store(true, Ordering::Relaxed);
    }

    /// Publishes `s`; returns the buffers of the snapshot it pushed out
    /// of the history, when no one holds that one any more.
    fn publish(&self, s: Arc<Snapshot>) -> Option<Vec<snapshot::Entry>> {
        let mut recycled = None;
        if let Ok(mut h) = self.history.lock() {
            if h.len() == HISTORY {
                recycled = h
                    .pop_front()
                    .and_then(|old| Arc::try_unwrap(old).ok())
                    .map(Snapshot::into_entries);
            }
            h.push_back(s.clone());
            // A snapshot past the clients' queues is only a baseline now:
            // its own encodings (and the older snapshots they hold) can go.
            if let Some(old) = h.len().checked_sub(CLIENT_QUEUE + 2).and_then(|i| h.get(i)) {
                old.forget_encodings();
            }
        }
        // No receivers is fine: nobody is watching.
        let _ = self.frames.send(s);
        recycled
    }

    fn stopped(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }
}

impl Drop for HostedWorld {
    fn drop(&mut self) {
        self.metrics.worlds.dec();
    }
}

/// A fresh control token: 128 random bits, hex.
pub fn token() -> anyhow::Result<String> {
    let mut b = [0u8; 16];
    getrandom::fill(&mut b).map_err(|e| anyhow::anyhow!("no randomness for a token: {e}"))?;
    Ok(b.iter().map(|x| format!("{x:02x}")).collect())
}

/// Compares two tokens in time independent of where they differ.
pub fn same_token(a: &str, b: &str) -> bool {
    a.len() == b.len()
        && a.bytes()
            .zip(b.bytes())
            .fold(0u8, |acc, (x, y)| acc | (x ^ y))
            == 0
}
