//! What one tick of a world publishes: every character's quantised state
//! (the exact integers both ends hold as delta baselines) and, filled in
//! lazily, the encoded stream entries: each (character, baseline tick)
//! is encoded at most once, when the first client that sees that
//! character and acknowledged that tick needs it, and shared by every
//! other such client. Characters nobody sees are never encoded.

use super::ModelSlot;
use footfall::{
    wire::{self, CharacterFrame, Quantized},
    world::{Agent, Controller, Mover, World},
};
use glam::Vec3;
use rayon::prelude::*;
use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

/// One character in a snapshot.
pub struct Entry {
    pub id: u32,
    pub slot: u32,
    /// Root position, world space (for interest tests).
    pub position: Vec3,
    /// Its controller's kind (`player`, `wander`, `path`).
    pub controller: &'static str,
    /// For a player driven by moves: the last move applied and the mover
    /// after it (echoed to the socket that drives it).
    pub echo: Option<(u64, Mover)>,
    pub q: Quantized,
}

fn echo(a: &Agent) -> Option<(u64, Mover)> {
    match &a.controller {
        Controller::Player(p) if p.moves.in_use() => Some((p.moves.applied(), a.mover)),
        _ => None,
    }
}

/// One character's entry bytes, and whether they are a delta.
pub struct EncodedEntry {
    pub bytes: Box<[u8]>,
    pub delta: bool,
}

/// The entries of a snapshot encoded against one baseline, each filled
/// on first use.
pub struct Encodings {
    baseline: Option<Arc<Snapshot>>,
    cells: Vec<OnceLock<EncodedEntry>>,
}

impl Encodings {
    /// Entry `i` (index into `Snapshot::entries`), encoding it now if no
    /// one has. `None` for a character of an unknown model slot.
    pub fn get(&self, snap: &Snapshot, i: usize, slots: &[ModelSlot]) -> Option<&EncodedEntry> {
        let e = snap.entries.get(i)?;
        let slot = slots.get(e.slot as usize)?;
        Some(self.cells.get(i)?.get_or_init(|| {
            let base = self
                .baseline
                .as_ref()
                .and_then(|b| b.entry(e.id))
                .filter(|b| b.slot == e.slot)
                .map(|b| &b.q);
            let mut bytes = Vec::with_capacity(160);
            wire::encode_entry(&mut bytes, e.id, e.slot, &e.q, &slot.layout, base);
            EncodedEntry {
                bytes: bytes.into_boxed_slice(),
                delta: base.is_some(),
            }
        }))
    }
}

pub struct Snapshot {
    pub tick: u64,
    /// Simulation time of this tick, microseconds (tick / rate).
    pub time_us: u64,
    /// Sorted by id.
    pub entries: Vec<Entry>,
    encoded: Mutex<HashMap<Option<u64>, Arc<Encodings>>>,
}

impl Snapshot {
    /// The state of `world` after its tick, written into `recycled`'s
    /// buffers when given (an old snapshot's entries nobody holds any
    /// more): once warm, a tick allocates no per-character state, so the
    /// server's memory stays flat however long it runs.
    pub fn capture(
        world: &World,
        slots: &[ModelSlot],
        dt: f32,
        recycled: Option<Vec<Entry>>,
    ) -> Self {
        thread_local! {
            static FRAME: std::cell::RefCell<CharacterFrame> = std::cell::RefCell::new(CharacterFrame::default());
        }
        let agents = world.agents();
        let mut entries = recycled.unwrap_or_default();
        entries.truncate(agents.len());
        let reused = entries.len();
        entries
            .par_iter_mut()
            .zip(&agents[..reused])
            .for_each(|(e, a)| {
                if let Some(slot) = slots.get(a.model) {
                    FRAME.with_borrow_mut(|f| {
                        f.capture_into(&a.character);
                        e.q.from_frame_into(f, &slot.layout);
                    });
                }
                e.id = a.id;
                e.slot = a.model as u32;
                e.position = a.character.root_position;
                e.controller = a.controller.kind();
                e.echo = echo(a);
            });
        let fresh: Vec<Entry> = agents[reused..]
            .par_iter()
            .filter_map(|a| {
                let slot = slots.get(a.model)?;
                let q = FRAME.with_borrow_mut(|f| {
                    f.capture_into(&a.character);
                    Quantized::from_frame(f, &slot.layout)
                });
                Some(Entry {
                    id: a.id,
                    slot: a.model as u32,
                    position: a.character.root_position,
                    controller: a.controller.kind(),
                    echo: echo(a),
                    q,
                })
            })
            .collect();
        entries.extend(fresh);
        // Characters of a model slot without a layout cannot be sent.
        entries.retain(|e| slots.get(e.slot as usize).is_some());
        let tick = world.tick();
        Self {
            tick,
            time_us: (tick as f64 * f64::from(dt) * 1e6).round() as u64,
            entries,
            encoded: Mutex::new(HashMap::new()),
        }
    }

    /// Gives back the entries' buffers for the next capture.
    pub fn into_entries(self) -> Vec<Entry> {
        self.entries
    }

    /// The entry of character `id`.
    pub fn entry(&self, id: u32) -> Option<&Entry> {
        self.entries
            .binary_search_by_key(&id, |e| e.id)
            .ok()
            .map(|i| &self.entries[i])
    }

    /// The encodings against `baseline` (deltas where the baseline
    /// snapshot has the same character with the same model, keyframes
    /// otherwise), or all keyframes for `None`: one set per baseline tick,
    /// shared.
    pub fn encodings(&self, baseline: Option<&Arc<Snapshot>>) -> Arc<Encodings> {
        let key = baseline.map(|b| b.tick);
        let mut map = self.encoded.lock().unwrap_or_else(|e| e.into_inner());
        map.entry(key)
            .or_insert_with(|| {
                Arc::new(Encodings {
                    baseline: baseline.cloned(),
                    cells: (0..self.entries.len()).map(|_| OnceLock::new()).collect(),
                })
            })
            .clone()
    }

    /// Drops the encodings (and with them the baselines they hold): called
    /// once no client can still be sent this snapshot.
    pub fn forget_encodings(&self) {
        self.encoded
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clear();
    }
}
