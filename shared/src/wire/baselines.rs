//! The states of the last few ticks, by tick and character id: what a
//! client keeps so that deltas against the tick it acknowledged can be
//! applied, and what a server keeps to code them.

use super::{frame::DecodedFrame, quantized::Quantized};

#[derive(Clone, Debug, Default)]
struct Slot {
    tick: Option<u64>,
    /// Sorted by id.
    states: Vec<(u32, Quantized)>,
}

/// A ring of the states of the last `ticks` ticks. Tick `t` lives in slot
/// `t % ticks`, so any tick within `ticks` of the newest one recorded is
/// kept, and an older one is dropped when a newer tick takes its slot.
/// Recycled states are reused: once warm, recording allocates nothing.
#[derive(Clone, Debug)]
pub struct Baselines {
    slots: Vec<Slot>,
    /// Recycled states, at most `most` of them (one full tick's worth),
    /// so a caller that only ever inserts owned states does not pile them
    /// up.
    spare: Vec<Quantized>,
    /// The most states any tick has held.
    most: usize,
}

impl Baselines {
    /// A ring holding `ticks` ticks (at least 1). It needs as many as the
    /// round trip is long in ticks, plus a few for jitter: 30 hold half a
    /// second at 60 Hz.
    pub fn new(ticks: usize) -> Self {
        Self {
            slots: vec![Slot::default(); ticks.max(1)],
            spare: Vec::new(),
            most: 0,
        }
    }

    pub fn ticks(&self) -> usize {
        self.slots.len()
    }

    /// The slot for `tick`, recycled if it holds an older tick; `None`
    /// when it holds a newer one.
    fn slot_for(&mut self, tick: u64) -> Option<usize> {
        let k = (tick % self.slots.len() as u64) as usize;
        let slot = &mut self.slots[k];
        match slot.tick {
            Some(t) if t == tick => {}
            Some(t) if t > tick => return None,
            _ => {
                self.spare.extend(slot.states.drain(..).map(|(_, q)| q));
                self.spare.truncate(self.most);
                slot.tick = Some(tick);
            }
        }
        Some(k)
    }

    /// Records `q` as character `id`'s state at `tick` (replacing any
    /// already there). Returns false, keeping nothing, when `tick` is too
    /// old for the ring (a newer tick holds its slot).
    pub fn insert(&mut self, tick: u64, id: u32, q: Quantized) -> bool {
        let Some(k) = self.slot_for(tick) else {
            return false;
        };
        let states = &mut self.slots[k].states;
        match states.binary_search_by_key(&id, |(i, _)| *i) {
            Ok(i) => {
                let old = std::mem::replace(&mut states[i].1, q);
                if self.spare.len() < self.most {
                    self.spare.push(old);
                }
            }
            Err(i) => states.insert(i, (id, q)),
        }
        self.most = self.most.max(states.len());
        true
    }

    /// [`Baselines::insert`] of a copy of `q`, made in a recycled state's
    /// buffers when one is free.
    pub fn insert_from(&mut self, tick: u64, id: u32, q: &Quantized) -> bool {
        if self.slot_for(tick).is_none() {
            return false;
        }
        let mut copy = self.spare.pop().unwrap_or_else(|| q.clone());
        copy.clone_from(q);
        self.insert(tick, id, copy)
    }

    /// Character `id`'s state at `tick`, if the ring holds it.
    pub fn get(&self, tick: u64, id: u32) -> Option<&Quantized> {
        let slot = &self.slots[(tick % self.slots.len() as u64) as usize];
        if slot.tick != Some(tick) {
            return None;
        }
        slot.states
            .binary_search_by_key(&id, |(i, _)| *i)
            .ok()
            .map(|k| &slot.states[k].1)
    }

    /// Whether any state is recorded at `tick`.
    pub fn has_tick(&self, tick: u64) -> bool {
        self.slots[(tick % self.slots.len() as u64) as usize].tick == Some(tick)
    }

    /// The newest tick recorded.
    pub fn latest(&self) -> Option<u64> {
        self.slots.iter().filter_map(|s| s.tick).max()
    }

    /// Records every character of a decoded frame at its tick: what a
    /// client does with each frame before acknowledging it.
    pub fn record(&mut self, frame: &DecodedFrame) -> bool {
        let tick = frame.header.tick;
        if self.slot_for(tick).is_none() {
            return false;
        }
        for c in &frame.characters {
            self.insert_from(tick, c.id, &c.q);
        }
        true
    }

    /// Forgets character `id` at every tick (deleted, or its id is about
    /// to be reused for another character).
    pub fn remove(&mut self, id: u32) {
        for slot in &mut self.slots {
            if let Ok(k) = slot.states.binary_search_by_key(&id, |(i, _)| *i) {
                let (_, q) = slot.states.remove(k);
                if self.spare.len() < self.most {
                    self.spare.push(q);
                }
            }
        }
    }

    /// Forgets everything (a new world), keeping the buffers.
    pub fn clear(&mut self) {
        for slot in &mut self.slots {
            self.spare.extend(slot.states.drain(..).map(|(_, q)| q));
            slot.tick = None;
        }
        self.spare.truncate(self.most);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::test_support::{layout, random_frame, Rng};

    #[test]
    fn keeps_the_last_ticks_and_drops_older_ones() {
        let layout = layout();
        let mut rng = Rng(31);
        let states: Vec<Quantized> = (0..4)
            .map(|_| Quantized::from_frame(&random_frame(&layout, &mut rng), &layout))
            .collect();
        let mut b = Baselines::new(3);
        assert!(b.insert(10, 7, states[0].clone()));
        assert!(b.insert_from(10, 3, &states[1]));
        assert!(b.insert(11, 7, states[2].clone()));
        assert_eq!(b.get(10, 7), Some(&states[0]));
        assert_eq!(b.get(10, 3), Some(&states[1]));
        assert_eq!(b.get(11, 7), Some(&states[2]));
        assert_eq!(b.get(11, 3), None);
        assert_eq!(b.get(9, 7), None);
        assert_eq!(b.latest(), Some(11));
        // Tick 13 takes tick 10's slot (13 % 3 == 10 % 3).
        assert!(b.insert_from(13, 7, &states[3]));
        assert_eq!(b.get(10, 7), None);
        assert!(!b.has_tick(10));
        assert_eq!(b.get(13, 7), Some(&states[3]));
        // Too old now: refused.
        assert!(!b.insert(10, 7, states[0].clone()));
        assert_eq!(b.get(10, 7), None);
        // Replacing.
        assert!(b.insert(13, 7, states[1].clone()));
        assert_eq!(b.get(13, 7), Some(&states[1]));
        b.remove(7);
        assert_eq!((b.get(13, 7), b.get(11, 7)), (None, None));
        b.insert(13, 1, states[0].clone());
        b.clear();
        assert_eq!((b.get(13, 1), b.latest()), (None, None));
        assert!(b.insert(1, 1, states[0].clone()));
    }
}
